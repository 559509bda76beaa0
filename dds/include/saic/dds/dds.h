// saic::dds's transport layer: the project's small RAII layer over the Cyclone DDS C API (the
// only place that calls dds_*): configuration, entities, QoS recipes, topics, readers, writers,
// waitsets, inboxes and waits with deadlines, Cyclone's writer statistics. It knows no saic
// topic: the protocol (the topic types and names, validators, phases, status) is in
// saic/dds/types.h, topics.h, validate.h and node.h. See dds/README.md.
#pragma once

#include "saic/dds/config.h"
#include "saic/dds/entity.h"
#include "saic/dds/error.h"
#include "saic/dds/inbox.h"
#include "saic/dds/qos.h"
#include "saic/dds/reader.h"
#include "saic/dds/sequence.h"
#include "saic/dds/statistics.h"
#include "saic/dds/topic.h"
#include "saic/dds/waitset.h"
#include "saic/dds/writer.h"
