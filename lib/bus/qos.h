// QoS of every topic class, built in one place.
// Thread safety: pure functions; the caller owns the returned QoS.
#ifndef GAMATR_BUS_QOS_H_
#define GAMATR_BUS_QOS_H_

#include <dds/dds.h>

#include "bus/topics.h"

namespace gamatr::bus {

struct QosOptions {
  int num_agents_hint = 16;         // pairing depth: one step of every agent
  double liveliness_lease_s = 2.0;  // a dead writer is noticed within this
  double max_blocking_s = 1.0;      // one dds_write may block this long
};

// Topic, writer and reader QoS of a class (dds_delete_qos after use).
dds_qos_t* MakeQos(QosClass c, const QosOptions& o);

}  // namespace gamatr::bus

#endif  // GAMATR_BUS_QOS_H_
