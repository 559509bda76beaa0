// saic::dds, the project's small RAII layer over the Cyclone DDS C API (the only place that
// calls dds_*): configuration, entities, QoS recipes, topics, readers, writers, waitsets,
// Cyclone's writer statistics.
// See dds/README.md for the topics and how the configuration is chosen.
#pragma once

#include "saic/dds/config.h"
#include "saic/dds/entity.h"
#include "saic/dds/error.h"
#include "saic/dds/qos.h"
#include "saic/dds/reader.h"
#include "saic/dds/sequence.h"
#include "saic/dds/statistics.h"
#include "saic/dds/topic.h"
#include "saic/dds/topics.h"
#include "saic/dds/types.h"
#include "saic/dds/waitset.h"
#include "saic/dds/writer.h"
