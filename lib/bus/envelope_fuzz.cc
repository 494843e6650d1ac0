// Fuzz target: the decoder of every received envelope (bus::DecodePayload)
// for every topic of the table. Byte 0 picks the topic; byte 1 bit 0 names
// another topic's schema instead of the topic's own, bit 1 takes the
// schema version from the next 4 bytes, bit 2 the payload hash from the
// next 8 (else it is the payload's own, so the parser is reached); the
// rest is the payload. An accepted payload is serialised again.
#include <google/protobuf/stubs/logging.h>

#include <cstdint>
#include <cstring>
#include <memory>
#include <string>

#include "bus/bus.h"
#include "bus/topics.h"

// Protobuf's parse warnings (invalid UTF-8 in a string field) are expected
// here by the million; they are discarded.
static const bool kQuietProtobuf = [] {
  google::protobuf::SetLogHandler(nullptr);
  return true;
}();

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using gamatr::bus::AllTopics;
  if (size < 2) return 0;
  const auto& topics = AllTopics();
  const size_t pick = data[0] % topics.size();
  const auto& topic = topics[pick];
  const std::string& schema = (data[1] & 1)
                                  ? topics[(pick + 1) % topics.size()].schema()
                                  : topic.schema();
  uint32_t version = gamatr::bus::kSchemaVersion;
  size_t offset = 2;
  if ((data[1] & 2) && size >= offset + 4) {
    std::memcpy(&version, data + offset, sizeof version);
    offset += 4;
  }
  uint64_t hash = 0;
  const bool given_hash = (data[1] & 4) && size >= offset + 8;
  if (given_hash) {
    std::memcpy(&hash, data + offset, sizeof hash);
    offset += 8;
  }
  if (!given_hash)
    hash = gamatr::bus::PayloadHash(data + offset, size - offset);
  std::unique_ptr<google::protobuf::Message> m(topic.prototype->New());
  std::string why;
  const gamatr::bus::Reject r = gamatr::bus::DecodePayload(
      schema, version, hash, data + offset, size - offset, m.get(), &why);
  if (r == gamatr::bus::Reject::kNone) m->SerializeAsString();
  return 0;
}
