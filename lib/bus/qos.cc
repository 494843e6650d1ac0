#include "bus/qos.h"

namespace gamatr::bus {

// One QoS per class serves topic, writer and reader alike (Cyclone ignores
// the policies that do not apply to an entity), so both sides always match.
//
// kPairing    reliable; keep-last depth = 4 x agents per key (key = worker
//             and agent), enough for a step of every agent plus slack;
//             volatile (a late joiner restarts at the next step).
// kTrajectory reliable; keep-all bounded to 64 samples per writer: when a
//             reader lags, dds_write blocks (max_blocking_s per call) and
//             the publisher retries; nothing is dropped.
// kLatched    reliable; transient-local; keep-last 1 per key (weights per
//             agent, control per kind), served to late joiners from the
//             writer's history (durability service history set to match).
// kMetrics    reliable; transient-local; keep-last 256 per key (source/name):
//             a monitor restarted within 256 iterations receives every
//             sample it missed from the writers' histories.
// kHeartbeat  reliable; transient-local keep-last 1; automatic liveliness
//             with lease liveliness_lease_s: a killed process's instances
//             become not-alive within the lease.
// kProbe      reliable; keep-last 1; volatile (latency tests).
// kBulk       reliable; keep-all bounded to 16 samples (throughput tests).
dds_qos_t* MakeQos(QosClass c, const QosOptions& o) {
  dds_qos_t* q = dds_create_qos();
  const dds_duration_t block =
      static_cast<dds_duration_t>(o.max_blocking_s * 1e9);
  dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, block);
  dds_qset_destination_order(q, DDS_DESTINATIONORDER_BY_SOURCE_TIMESTAMP);
  auto latched = [&](int depth) {
    dds_qset_durability(q, DDS_DURABILITY_TRANSIENT_LOCAL);
    dds_qset_history(q, DDS_HISTORY_KEEP_LAST, depth);
    dds_qset_durability_service(q, 0, DDS_HISTORY_KEEP_LAST, depth,
                                DDS_LENGTH_UNLIMITED, DDS_LENGTH_UNLIMITED,
                                DDS_LENGTH_UNLIMITED);
  };
  switch (c) {
    case QosClass::kPairing:
      dds_qset_durability(q, DDS_DURABILITY_VOLATILE);
      dds_qset_history(q, DDS_HISTORY_KEEP_LAST,
                       4 * (o.num_agents_hint > 0 ? o.num_agents_hint : 1));
      break;
    case QosClass::kTrajectory:
      dds_qset_durability(q, DDS_DURABILITY_VOLATILE);
      dds_qset_history(q, DDS_HISTORY_KEEP_ALL, 0);
      dds_qset_resource_limits(q, 64, DDS_LENGTH_UNLIMITED,
                               DDS_LENGTH_UNLIMITED);
      break;
    case QosClass::kLatched:
      latched(1);
      break;
    case QosClass::kMetrics:
      latched(kMetricsKeepLast);
      break;
    case QosClass::kHeartbeat:
      latched(1);
      dds_qset_liveliness(
          q, DDS_LIVELINESS_AUTOMATIC,
          static_cast<dds_duration_t>(o.liveliness_lease_s * 1e9));
      break;
    case QosClass::kProbe:
      dds_qset_durability(q, DDS_DURABILITY_VOLATILE);
      dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 1);
      break;
    case QosClass::kBulk:
      dds_qset_durability(q, DDS_DURABILITY_VOLATILE);
      dds_qset_history(q, DDS_HISTORY_KEEP_ALL, 0);
      dds_qset_resource_limits(q, 16, DDS_LENGTH_UNLIMITED,
                               DDS_LENGTH_UNLIMITED);
      break;
  }
  return q;
}

}  // namespace gamatr::bus
