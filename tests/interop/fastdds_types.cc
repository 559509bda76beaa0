// The Fast DDS types of idl/saic_topics.idl as fastddsgen 2.3 writes them, compiled here:
// its saic_topics.cxx names the array bound DROP_REASONS (ProcessStatus.drops) unqualified
// outside namespace saic::msg, which does not compile on its own; this brings the constant
// into scope and leaves the generated file as it is.
#include "saic_topics.h"
using saic::msg::DROP_REASONS;
#include "saic_topics.cxx"
