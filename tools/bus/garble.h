// Garbled envelopes for fault injection (gamatr-bus garble): per topic,
// samples that every receiver must drop, in six kinds cycled in order:
//   truncated    a valid payload cut short after the writer hashed it
//   bit-flipped  1-8 bits of a valid payload flipped after hashing
//   schema       another topic's schema name
//   version      a schema version that does not exist
//   inconsistent a well-formed message whose fields disagree (per topic)
//   huge-size    a payload declaring a length-delimited field of ~2 GB
// Each sample says the reason a receiver must count it under, found by
// running the receivers' own decoder (bus::DecodePayload) on it.
// Thread safety: a Garbler is used from one thread.
#ifndef GAMATR_TOOLS_BUS_GARBLE_H_
#define GAMATR_TOOLS_BUS_GARBLE_H_

#include <cstdint>
#include <random>
#include <string>

#include "bus/bus.h"

namespace gamatr::tool {

struct GarbledSample {
  std::string schema;
  uint32_t version = 0;
  uint64_t hash = 0;
  std::string payload;
  const char* kind = "";
  bus::Reject expect = bus::Reject::kNone;  // what DecodePayload says
};

class Garbler {
 public:
  // Every random draw from (seed, topic name); fails on an unknown topic.
  static Status Create(const std::string& topic, uint64_t seed,
                       std::unique_ptr<Garbler>* out);
  // Sample i of the topic (kind i % 6).
  GarbledSample Make(uint64_t i);

 private:
  Garbler(const bus::TopicInfo* info, uint64_t seed);
  const bus::TopicInfo* info_;
  std::mt19937_64 rng_;
  std::string valid_;         // a well-formed payload of the topic
  std::string inconsistent_;  // one that fails CheckMessage
};

}  // namespace gamatr::tool

#endif  // GAMATR_TOOLS_BUS_GARBLE_H_
