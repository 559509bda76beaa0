// The flood of dds_flood (flood_test.sh): a participant that is not one of the run's writes, as
// fast as it can, well-formed and malformed samples on every topic the system uses, in every
// partition. The well-formed ones are the run's own samples as it hears them, altered in what
// they carry (a cell, a code, an action, a version, an incarnation) and sent again under the
// run's own keys: the samples a reader would believe but for the pinned writers (saic/dds/pin.h).
// The malformed ones are out of every range. Channel settings are forged for another run only:
// they are the operator's door, open to any participant without DDS Security (dds/README.md).
#pragma once

namespace saic::test {

// Floods domain `domain` (a team of `agents`) for `seconds`; prints what it wrote, per topic and
// in all, and returns 0 (1 when it never heard the run, so nothing well-formed could be forged).
int RunFlood(int domain, int agents, double seconds);

}  // namespace saic::test
