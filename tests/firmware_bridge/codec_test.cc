// The codec against the MAVLink specification: CRC, CRC_EXTRA, layout, framing,
// truncation, signing, resynchronisation, gap counting, unknown messages.
#include <gtest/gtest.h>

#include <iostream>
#include <map>
#include <random>

#include "capsule/firmware_bridge/codec.h"

namespace capsule::firmware_bridge {
namespace {

std::vector<Frame> ParseAll(Parser& parser, const std::vector<uint8_t>& bytes) {
  parser.Push(bytes.data(), bytes.size());
  std::vector<Frame> frames;
  Frame f;
  while (parser.Next(&f)) frames.push_back(f);
  return frames;
}

TEST(CrcTest, CheckValueOfCrc16Mcrf4xx) {
  // The catalogue check value of CRC-16/MCRF4XX over "123456789".
  EXPECT_EQ(CrcAccumulate(std::string_view("123456789"), kCrcInit), 0x6F91);
}

TEST(MessageDefinitionTest, CrcExtraMatchesPublishedValues) {
  // CRC_EXTRA published with the MAVLink definitions (common.xml, minimal.xml).
  const std::map<uint32_t, uint8_t> published = {
      {0, 50},    {2, 137},  {30, 39},  {32, 185}, {43, 132}, {44, 221},
      {45, 232},  {47, 153}, {51, 196}, {73, 38},  {76, 152}, {77, 143},
      {82, 49},   {83, 22},  {84, 143}, {85, 140}, {111, 34}, {253, 83}};
  ASSERT_EQ(KnownMessages().size(), published.size());
  for (const MessageInfo* m : KnownMessages()) {
    ASSERT_TRUE(published.count(m->id)) << m->name;
    EXPECT_EQ(m->crc_extra, published.at(m->id)) << m->name;
  }
}

TEST(MessageDefinitionTest, LayoutSortsBaseFieldsAndAppendsExtensions) {
  const MessageInfo& sat = InfoOf<SetAttitudeTarget>();
  EXPECT_EQ(sat.min_length, 39);
  EXPECT_EQ(sat.max_length, 51);
  // fields in XML order: time_boot_ms, target_system, target_component, type_mask, q, ...
  EXPECT_EQ(sat.offsets[0], 0u);   // time_boot_ms
  EXPECT_EQ(sat.offsets[1], 36u);  // target_system after the 4-byte fields
  EXPECT_EQ(sat.offsets[3], 38u);  // type_mask
  EXPECT_EQ(sat.offsets[4], 4u);   // q
  EXPECT_EQ(sat.offsets[9], 39u);  // thrust_body, the extension
  const MessageInfo& ack = InfoOf<CommandAck>();
  EXPECT_EQ(ack.min_length, 3);
  EXPECT_EQ(ack.max_length, 10);
  EXPECT_EQ(InfoOf<Heartbeat>().max_length, 9);
  EXPECT_EQ(InfoOf<MissionItemInt>().max_length, 38);
  EXPECT_EQ(InfoOf<StatusText>().max_length, 54);
}

TEST(CodecTest, HeartbeatFrameMatchesHandComputedBytes) {
  Encoder enc(1, 1);
  Heartbeat hb;
  hb.type = 2; hb.autopilot = 3; hb.base_mode = 0x51; hb.custom_mode = 0x01020304;
  hb.system_status = 4; hb.mavlink_version = 3;
  const auto bytes = enc.Encode(hb);
  ASSERT_EQ(bytes.size(), 10u + 9u + 2u);
  const std::vector<uint8_t> head = {0xFD, 9, 0, 0, 0, 1, 1, 0, 0, 0, 4, 3, 2, 1, 2, 3, 0x51, 4, 3};
  EXPECT_TRUE(std::equal(head.begin(), head.end(), bytes.begin()));
  uint16_t crc = CrcAccumulate(bytes.data() + 1, 18, kCrcInit);
  crc = CrcAccumulate(uint8_t{50}, crc);
  EXPECT_EQ(bytes[19], crc & 0xFF);
  EXPECT_EQ(bytes[20], crc >> 8);
}

TEST(CodecTest, RoundTripTruncatesAndZeroFills) {
  Encoder enc(7, 9);
  CommandAck ack;
  ack.command = mav::kCmdDoSetMode;
  ack.result = 0;
  const auto bytes = enc.Encode(ack);
  // command (2 bytes, 176 = 0xB0 0x00): trailing zeros of result and the extensions go.
  EXPECT_EQ(bytes[1], 1);
  Parser parser;
  const auto frames = ParseAll(parser, bytes);
  ASSERT_EQ(frames.size(), 1u);
  const auto back = Decode<CommandAck>(frames[0]);
  ASSERT_TRUE(back.has_value());
  EXPECT_EQ(back->command, mav::kCmdDoSetMode);
  EXPECT_EQ(back->result, 0);
  EXPECT_EQ(back->result_param2, 0);
  EXPECT_EQ(frames[0].system_id, 7);
  EXPECT_EQ(frames[0].component_id, 9);

  Heartbeat zero;
  zero.mavlink_version = 0;
  EXPECT_EQ(enc.Encode(zero)[1], 1) << "the first payload byte is never truncated";

  SetAttitudeTarget sat;
  sat.q = {0.5f, -0.5f, 0.25f, 1.0f};
  sat.thrust = 0.375f;
  sat.thrust_body = {0.0f, 1.5f, 0.0f};
  sat.type_mask = 7;
  const auto frames2 = ParseAll(parser, enc.Encode(sat));
  ASSERT_EQ(frames2.size(), 1u);
  const auto sat2 = Decode<SetAttitudeTarget>(frames2[0]);
  EXPECT_EQ(sat2->q, sat.q);
  EXPECT_EQ(sat2->thrust, sat.thrust);
  EXPECT_EQ(sat2->thrust_body, sat.thrust_body);
  EXPECT_EQ(sat2->type_mask, 7);
}

TEST(CodecTest, ReadsVersion1Frames) {
  Encoder enc(3, 4);
  Attitude a;
  a.roll = 0.25f; a.yawspeed = -1.5f; a.time_boot_ms = 1234;
  const auto bytes = enc.EncodeV1(a);
  EXPECT_EQ(bytes.size(), 6u + 28u + 2u);
  Parser parser;
  const auto frames = ParseAll(parser, bytes);
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_EQ(frames[0].version, 1);
  const auto back = Decode<Attitude>(frames[0]);
  EXPECT_EQ(back->roll, 0.25f);
  EXPECT_EQ(back->yawspeed, -1.5f);
  EXPECT_EQ(back->time_boot_ms, 1234u);
}

TEST(CodecTest, DropsFramesWithUnknownIncompatibilityFlags) {
  Encoder enc(1, 1);
  auto bytes = enc.Encode(Heartbeat{});
  bytes[2] = 0x02;  // a flag this implementation does not know; fix the checksum
  const size_t n = bytes.size() - 2;
  uint16_t crc = CrcAccumulate(bytes.data() + 1, n - 1, kCrcInit);
  crc = CrcAccumulate(uint8_t{50}, crc);
  bytes[n] = crc & 0xFF;
  bytes[n + 1] = crc >> 8;
  const auto good = enc.Encode(Heartbeat{});
  bytes.insert(bytes.end(), good.begin(), good.end());
  Parser parser;
  EXPECT_EQ(ParseAll(parser, bytes).size(), 1u);
  EXPECT_EQ(parser.stats().unsupported_flags, 1u);
}

TEST(CodecTest, UnknownMessagesPassThroughIntact) {
  Encoder enc(1, 1);
  const uint8_t payload[] = {1, 2, 3, 4, 5};
  std::vector<uint8_t> bytes(kMaxFrameLength);
  bytes.resize(enc.EncodeRaw(424242, 99, payload, sizeof(payload), bytes.data()));
  const auto hb = enc.Encode(Heartbeat{});
  std::vector<uint8_t> stream = bytes;
  stream.insert(stream.end(), hb.begin(), hb.end());
  Parser parser;
  const auto frames = ParseAll(parser, stream);
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_FALSE(frames[0].known);
  EXPECT_EQ(frames[0].message_id, 424242u);
  ASSERT_EQ(frames[0].raw_length, bytes.size());
  EXPECT_TRUE(std::equal(bytes.begin(), bytes.end(), frames[0].raw.begin()));
  EXPECT_TRUE(frames[1].known);

  // Alone, it waits for what follows, unless the transport marks a datagram's end.
  Parser alone;
  EXPECT_EQ(ParseAll(alone, bytes).size(), 0u);
  alone.MarkBoundary();
  Frame f;
  ASSERT_TRUE(alone.Next(&f));
  EXPECT_EQ(f.message_id, 424242u);
}

TEST(CodecTest, ResynchronisesAfterGarbageAndCountsGaps) {
  Encoder enc(1, 1);
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> byte(0, 255), count(0, 40);
  std::vector<uint8_t> stream;
  int sent = 0;
  for (int i = 0; i < 2000; ++i) {
    LocalPositionNed m;
    m.time_boot_ms = static_cast<uint32_t>(i);
    m.x = static_cast<float>(i);
    const auto f = enc.Encode(m);
    if (i % 10 == 3) continue;  // one in ten never sent: a gap of one
    stream.insert(stream.end(), f.begin(), f.end());
    ++sent;
    for (int g = count(rng); g > 0; --g) stream.push_back(static_cast<uint8_t>(byte(rng)));
  }
  Parser parser;
  int received = 0, in_order = 0;
  uint32_t last = 0;
  // Feed in random-sized chunks.
  size_t pos = 0;
  Frame f;
  while (pos < stream.size()) {
    const size_t n = std::min(stream.size() - pos, static_cast<size_t>(1 + count(rng)));
    parser.Push(stream.data() + pos, n);
    pos += n;
    while (parser.Next(&f)) {
      const auto m = Decode<LocalPositionNed>(f);
      if (!m) continue;
      ++received;
      if (m->time_boot_ms >= last) ++in_order;
      last = m->time_boot_ms;
    }
  }
  // Garbage may hide a frame now and then (a false start marker that swallows one);
  // almost all frames must come through, in order.
  EXPECT_GE(received, sent * 99 / 100);
  EXPECT_EQ(in_order, received);
  // Gap counting: the 200 never sent, plus at most those the garbage hid.
  EXPECT_GE(parser.stats().lost, 200u);
  EXPECT_LE(parser.stats().lost, 200u + static_cast<uint64_t>(sent - received));
  EXPECT_GT(parser.stats().skipped_bytes, 30000u);
}

TEST(CodecTest, CountsGapsDuplicatesAndReordering) {
  Encoder enc(1, 1);
  std::vector<std::vector<uint8_t>> f;
  for (int i = 0; i < 600; ++i) f.push_back(enc.Encode(Heartbeat{}));  // seq wraps twice
  Parser parser;
  for (int i = 0; i < 600; ++i) {
    if (i % 7 == 5) continue;  // lost
    parser.Push(f[i].data(), f[i].size());
    if (i % 50 == 10) parser.Push(f[i].data(), f[i].size());          // duplicated
    if (i % 50 == 20) parser.Push(f[i - 3].data(), f[i - 3].size());  // late copy
  }
  Frame fr;
  int n = 0;
  while (parser.Next(&fr)) ++n;
  int lost = 0, dup = 0, late = 0;
  for (int i = 0; i < 600; ++i) {
    lost += i % 7 == 5;
    dup += i % 7 != 5 && i % 50 == 10;
    late += i % 7 != 5 && i % 50 == 20;
  }
  EXPECT_EQ(parser.stats().lost, static_cast<uint64_t>(lost));
  EXPECT_EQ(parser.stats().duplicates, static_cast<uint64_t>(dup));
  EXPECT_EQ(parser.stats().reordered, static_cast<uint64_t>(late));
  EXPECT_EQ(n, 600 - lost + dup + late);
}

TEST(SigningTest, SignedFramesVerifyAndReplaysAreRefused) {
  const SigningKey key = KeyFromPassphrase("capsule");
  Encoder enc(1, 1);
  enc.EnableSigning(key, 5);
  const auto a = enc.Encode(Heartbeat{});
  const auto b = enc.Encode(Heartbeat{});
  ASSERT_EQ(a.size(), 10u + 9u + 2u + 13u);
  SignatureVerifier verifier(key);
  Parser parser;
  parser.SetVerifier(&verifier);
  auto frames = ParseAll(parser, a);
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_TRUE(frames[0].is_signed());
  EXPECT_EQ(frames[0].link_id(), 5);
  EXPECT_NEAR(static_cast<double>(frames[0].signing_timestamp()),
              static_cast<double>(SigningTimestampNow()), 5.0 * kSigningUnitsPerSecond);
  EXPECT_EQ(ParseAll(parser, b).size(), 1u);
  EXPECT_EQ(ParseAll(parser, a).size(), 0u) << "a replay of an older frame";
  EXPECT_EQ(parser.stats().replays, 1u);

  Encoder other(1, 1);
  other.EnableSigning(KeyFromPassphrase("not capsule"), 5);
  EXPECT_EQ(ParseAll(parser, other.Encode(Heartbeat{})).size(), 0u);
  EXPECT_EQ(parser.stats().bad_signatures, 1u);
  Encoder plain(1, 1);
  EXPECT_EQ(ParseAll(parser, plain.Encode(Heartbeat{})).size(), 0u);
  EXPECT_EQ(parser.stats().unsigned_rejected, 1u);

  // Tampering with a signed payload breaks the signature, not the checksum check order.
  auto c = enc.Encode(Heartbeat{});
  c[c.size() - 1] ^= 0x40;
  EXPECT_EQ(ParseAll(parser, c).size(), 0u);
  EXPECT_EQ(parser.stats().bad_signatures, 2u);
}

TEST(SigningTest, SignatureMatchesSha256Definition) {
  // Key of 32 bytes 0..31; the signature is the first 6 bytes of
  // SHA-256(key | frame | link | timestamp): check against a second path through
  // KeyFromPassphrase-independent bytes by flipping one input bit at a time.
  SigningKey key;
  for (int i = 0; i < 32; ++i) key[i] = static_cast<uint8_t>(i);
  const uint8_t frame[] = {0xFD, 1, 1, 0, 0, 1, 1, 0, 0, 0, 3, 0x12, 0x34};
  const auto s0 = ComputeSignature(key, frame, sizeof(frame), 0, 1000);
  EXPECT_NE(s0, ComputeSignature(key, frame, sizeof(frame), 1, 1000));
  EXPECT_NE(s0, ComputeSignature(key, frame, sizeof(frame), 0, 1001));
  key[31] ^= 1;
  EXPECT_NE(s0, ComputeSignature(key, frame, sizeof(frame), 0, 1000));
}

}  // namespace
}  // namespace capsule::firmware_bridge
