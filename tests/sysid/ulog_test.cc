// The ULog reader on files written byte by byte from the specification (ulog_writer.h).
#include "capsule/sysid/ulog.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "ulog_writer.h"

namespace capsule::sysid {
namespace {

using testing::Packer;
using testing::UlogWriter;

// The sample layout of the crafted topic "imu" (60 bytes, 57 without the trailing padding):
// timestamp 0, gyro[3] 8, acc.{x,y,z} 20, arr[2].{x,y,z} 32, flag 56, _padding0 57..59.
std::vector<std::uint8_t> ImuSample(std::uint64_t t_us, float base, bool with_padding) {
  Packer p;
  p.Add(t_us);
  for (int i = 0; i < 3; ++i) p.Add(base + i);         // gyro
  for (int i = 0; i < 3; ++i) p.Add(base + 10 + i);    // acc
  for (int i = 0; i < 6; ++i) p.Add(base + 20 + i);    // arr
  p.Add(static_cast<std::uint8_t>(7));
  if (with_padding) p.Zeros(3);
  return p.bytes();
}

void WriteDefinitions(UlogWriter& w) {
  w.InfoString("sys_name", "CapsuleSim");
  std::vector<std::uint8_t> release;
  UlogWriter::PutTo(release, static_cast<std::uint32_t>(0x010402ff));
  w.Info("uint32_t ver_sw_release", release);
  // The nested type is used before it is defined, as the specification allows.
  w.Format("imu:uint64_t timestamp;float[3] gyro;vec3 acc;vec3[2] arr;uint8_t flag;uint8_t[3] _padding0;");
  w.Format("vec3:float x;float y;float z;");
  w.MultiInfo("char[5] boot", "hello", false);
  w.MultiInfo("char[6] boot", " world", true);
  w.MultiInfo("char[3] boot", "two", false);
  w.ParamFloat("MPC_THR_HOVER", 0.5f);
  w.ParamInt("SYS_AUTOSTART", 10020);
  w.DefaultParamFloat("MPC_THR_HOVER", 0.4f, 3);
}

std::vector<std::uint8_t> CraftedLog() {
  UlogWriter w;
  WriteDefinitions(w);
  w.Subscribe(0, 0, "imu");
  w.Subscribe(1, 1, "imu");
  w.Data(0, ImuSample(2000000, 1.0f, false));  // trailing padding left out
  w.Data(1, ImuSample(2000500, 100.0f, true));
  w.Log('3', 2000600, "[sensors] no barometer");
  w.Sync();
  w.Data(0, ImuSample(2001000, 2.0f, true));
  w.LogTagged('6', 42, 2001100, "[logger] tagged");
  w.Dropout(62);
  w.ParamFloat("MPC_THR_HOVER", 0.45f);
  w.Data(0, ImuSample(2002000, 3.0f, false));
  return w.bytes();
}

Ulog Parse(const std::vector<std::uint8_t>& b, const UlogReadOptions& o = {}) {
  return ParseUlog(b.data(), b.size(), "test.ulg", o);
}

void ExpectBytesAccountedFor(const Ulog& log) {
  const UlogStats& s = log.stats();
  EXPECT_EQ(16 + s.parsed_bytes + s.dropped_bytes + s.skipped_bytes, s.file_bytes);
  std::size_t by_type = 0;
  for (const auto& [type, c] : s.by_type) by_type += c.bytes;
  EXPECT_EQ(by_type, s.parsed_bytes);
}

TEST(Ulog, ReadsEveryMessageTypeOfACraftedFile) {
  const auto bytes = CraftedLog();
  const Ulog log = Parse(bytes);
  EXPECT_EQ(log.version(), 1);
  EXPECT_EQ(log.start_time_us(), 1000000u);
  EXPECT_EQ(log.last_time_us(), 2002000u);
  EXPECT_NEAR(log.duration_s(), 1.002, 1e-12);
  EXPECT_TRUE(log.warnings().empty()) << log.warnings().front().text;
  ExpectBytesAccountedFor(log);

  ASSERT_NE(log.FindInfo("sys_name"), nullptr);
  EXPECT_EQ(log.FindInfo("sys_name")->ToString(), "CapsuleSim");
  EXPECT_EQ(log.FindInfo("ver_sw_release")->ToString(), std::to_string(0x010402ff));
  ASSERT_EQ(log.multi_info().size(), 2u);
  EXPECT_EQ(log.multi_info()[0].Joined(), "hello world");
  EXPECT_EQ(log.multi_info()[1].Joined(), "two");

  ASSERT_EQ(log.parameters().size(), 2u);
  EXPECT_EQ(log.FindParameter("MPC_THR_HOVER")->value, 0.5);
  EXPECT_EQ(log.FindParameter("SYS_AUTOSTART")->value, 10020.0);
  EXPECT_EQ(log.FindParameter("SYS_AUTOSTART")->type, UlogType::kInt32);
  ASSERT_EQ(log.parameter_changes().size(), 1u);
  EXPECT_EQ(log.parameter_changes()[0].timestamp_us, 2001000u);
  EXPECT_NEAR(log.parameter_changes()[0].parameter.value, 0.45, 1e-7);
  ASSERT_EQ(log.default_parameters().size(), 1u);
  EXPECT_TRUE(log.default_parameters()[0].system_default);
  EXPECT_TRUE(log.default_parameters()[0].current_setup_default);
  EXPECT_NEAR(log.default_parameters()[0].parameter.value, 0.4, 1e-7);

  ASSERT_EQ(log.log_messages().size(), 2u);
  EXPECT_EQ(log.log_messages()[0].text, "[sensors] no barometer");
  EXPECT_EQ(log.log_messages()[0].LevelName(), "ERROR");
  EXPECT_FALSE(log.log_messages()[0].tagged);
  EXPECT_TRUE(log.log_messages()[1].tagged);
  EXPECT_EQ(log.log_messages()[1].tag, 42);
  EXPECT_EQ(log.log_messages()[1].timestamp_us, 2001100u);
  EXPECT_EQ(log.log_messages()[1].LevelName(), "INFO");
  EXPECT_EQ(log.sync_count(), 1u);
  ASSERT_EQ(log.dropouts().size(), 1u);
  EXPECT_NEAR(log.dropouts()[0].duration_s, 0.062, 1e-12);
  EXPECT_EQ(log.dropouts()[0].timestamp_us, 2001000u);

  ASSERT_EQ(log.topics().size(), 2u);
  const UlogTopic& imu = log.Topic("imu", 0);
  EXPECT_EQ(imu.count(), 3u);
  EXPECT_EQ(imu.message_size(), 57u);
  EXPECT_EQ(imu.bytes_in_file(), 3 * (3 + 2) + 57 + 60 + 57u);
  EXPECT_EQ(imu.timestamps_us(), (std::vector<std::uint64_t>{2000000, 2001000, 2002000}));
  // 1 timestamp + 3 gyro + 3 acc + 6 arr + 1 flag; padding is not a field.
  EXPECT_EQ(imu.fields().size(), 14u);
  EXPECT_EQ(imu.FindField("_padding0"), nullptr);
  EXPECT_EQ(imu.Value(1, imu.Field("gyro[2]")), 4.0);
  EXPECT_EQ(imu.Value(2, imu.Field("acc.y")), 14.0);
  EXPECT_EQ(imu.Value(0, imu.Field("arr[1].z")), 26.0);
  EXPECT_EQ(imu.Value(0, imu.Field("flag")), 7.0);
  EXPECT_EQ(imu.Field("arr[1].z").offset, 52u);
  EXPECT_EQ(imu.Column(imu.Field("gyro[0]")), (std::vector<double>{1, 2, 3}));
  const UlogTopic& imu1 = log.Topic("imu", 1);
  EXPECT_EQ(imu1.instance(), 1);
  EXPECT_EQ(imu1.Value(0, imu1.Field("acc.x")), 110.0);
  EXPECT_THROW(log.Topic("imu", 2), std::invalid_argument);
  EXPECT_THROW(imu.Field("gyro[3]"), std::invalid_argument);
  EXPECT_THROW(imu.Value(3, imu.Field("flag")), std::out_of_range);
}

TEST(Ulog, ErrorsNameTheTopicFieldAndInstance) {
  const Ulog log = Parse(CraftedLog());
  try {
    log.Topic("imu", 2);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("instances with data: 0, 1"), std::string::npos) << e.what();
  }
}


TEST(Ulog, ReadsVersionZeroHeadersWithoutFlagBits) {
  UlogWriter w(0);
  WriteDefinitions(w);
  w.Subscribe(0, 0, "imu");
  w.Data(0, ImuSample(1500000, 1.0f, true));
  const Ulog log = Parse(w.bytes());
  EXPECT_EQ(log.version(), 0);
  EXPECT_EQ(log.stats().by_type.count('B'), 0u);
  EXPECT_EQ(log.Topic("imu").count(), 1u);
  ExpectBytesAccountedFor(log);
}

TEST(Ulog, RefusesUnknownIncompatibleFlagsAndIgnoresCompatibleOnes) {
  {
    UlogWriter w;
    w.FlagBits(0xff, 0, {});  // compatible bits: ignored
    WriteDefinitions(w);
    EXPECT_NO_THROW(Parse(w.bytes()));
  }
  {
    UlogWriter w;
    w.FlagBits(0, 0x02, {});
    WriteDefinitions(w);
    try {
      Parse(w.bytes());
      FAIL() << "an unknown incompatible bit must be refused";
    } catch (const UlogError& e) {
      EXPECT_EQ(e.offset(), 16u);
      EXPECT_NE(std::string(e.what()).find("incompat_flags[0] = 0x02"), std::string::npos) << e.what();
    }
  }
  {
    UlogWriter w;
    w.FlagBits(0, 0, {}, 0x80);  // a bit in incompat_flags[1]
    EXPECT_THROW(Parse(w.bytes()), UlogError);
  }
}

TEST(Ulog, ReadsDataAppendedAfterACutMessage) {
  UlogWriter w;
  WriteDefinitions(w);
  w.Subscribe(0, 0, "imu");
  w.Data(0, ImuSample(2000000, 1.0f, true));
  // The logger stopped in the middle of a message: keep half of one.
  UlogWriter half;
  half.bytes().clear();
  half.Data(0, ImuSample(2001000, 9.0f, true));
  half.bytes().resize(half.bytes().size() / 2);
  w.Raw(half.bytes());
  const std::uint64_t offset = w.bytes().size();
  w.FlagBits(0, 0x01, {offset});
  // Appended data: a message valid in the data section.
  w.Data(0, ImuSample(2002000, 3.0f, true));
  const Ulog log = Parse(w.bytes());
  ASSERT_EQ(log.appended_offsets().size(), 1u);
  EXPECT_EQ(log.appended_offsets()[0], offset);
  const UlogTopic& imu = log.Topic("imu");
  ASSERT_EQ(imu.count(), 2u);
  EXPECT_EQ(imu.Value(1, imu.Field("gyro[0]")), 3.0);
  EXPECT_EQ(log.stats().dropped_bytes, half.bytes().size());
  ASSERT_EQ(log.warnings().size(), 1u);
  EXPECT_NE(log.warnings()[0].text.find("appended data cuts"), std::string::npos);
  ExpectBytesAccountedFor(log);
}

TEST(Ulog, RejectsAppendedOffsetsOutsideTheFile) {
  UlogWriter w;
  WriteDefinitions(w);
  w.FlagBits(0, 0x01, {w.bytes().size() + 10});
  EXPECT_THROW(Parse(w.bytes()), UlogError);
}

TEST(Ulog, DropsAPartialFinalMessageWithAWarning) {
  auto bytes = CraftedLog();
  bytes.resize(bytes.size() - 5);
  const Ulog log = Parse(bytes);
  EXPECT_EQ(log.Topic("imu").count(), 2u);  // the last sample is cut
  ASSERT_EQ(log.warnings().size(), 1u);
  EXPECT_NE(log.warnings()[0].text.find("file ends inside a 'D' message"), std::string::npos);
  EXPECT_EQ(log.stats().dropped_bytes, 3 + 2 + 57 - 5u);
  ExpectBytesAccountedFor(log);
}

TEST(Ulog, CorruptMessageThrowsWithItsOffsetOrResyncsAtTheNextSync) {
  UlogWriter w;
  WriteDefinitions(w);
  w.Subscribe(0, 0, "imu");
  w.Data(0, ImuSample(2000000, 1.0f, true));
  const std::size_t bad = w.bytes().size();
  w.Data(7, ImuSample(2000500, 5.0f, true));  // msg_id 7 has no subscription
  w.Sync();
  w.Data(0, ImuSample(2001000, 2.0f, true));
  UlogReadOptions strict;
  strict.resync_on_corruption = false;
  try {
    Parse(w.bytes(), strict);
    FAIL();
  } catch (const UlogError& e) {
    EXPECT_EQ(e.offset(), bad);
    const std::string what = e.what();
    EXPECT_NE(what.find("test.ulg: byte " + std::to_string(bad)), std::string::npos) << what;
    EXPECT_NE(what.find("msg_id 7 without a subscription"), std::string::npos) << what;
  }
  const Ulog log = Parse(w.bytes());
  EXPECT_EQ(log.Topic("imu").count(), 2u);
  ASSERT_EQ(log.warnings().size(), 1u);
  EXPECT_EQ(log.warnings()[0].offset, bad);
  EXPECT_EQ(log.stats().skipped_bytes, 3 + 2 + 60 + 3 + 8u);
  ExpectBytesAccountedFor(log);

  // Without a sync message after it, the corruption is an error even when resyncing.
  UlogWriter v;
  WriteDefinitions(v);
  v.Subscribe(0, 0, "imu");
  v.Data(0, ImuSample(2000000, 1.0f, false).size() > 0 ? std::vector<std::uint8_t>(10, 0)
                                                       : std::vector<std::uint8_t>());
  EXPECT_THROW(Parse(v.bytes()), UlogError);
}

TEST(Ulog, RejectsBadFormatsWithTheReason) {
  auto expect_error = [](const std::string& format, const std::string& reason) {
    UlogWriter w;
    w.Format(format);
    w.Subscribe(0, 0, "t");
    UlogReadOptions strict;
    strict.resync_on_corruption = false;
    try {
      Parse(w.bytes(), strict);
      FAIL() << format;
    } catch (const UlogError& e) {
      EXPECT_NE(std::string(e.what()).find(reason), std::string::npos) << e.what();
    }
  };
  expect_error("t:uint64_t timestamp;t inner;", "contains itself");
  expect_error("t:uint64_t timestamp;missing m;", "no format definition for type 'missing'");
  expect_error("t:float x;", "no timestamp field");
  expect_error("t:uint64_t timestamp;float[0] x;", "array length");
  expect_error("t:uint64_t timestamp;float[a] x;", "array length");
  expect_error("t:uint64_t timestamp;floatx;", "is not 'type name'");
  expect_error("t:float timestamp;", "timestamp of type 'float'");
  expect_error("t:uint64_t timestamp;uint8_t[65535] a;uint8_t[65535] b;", "larger than 65535 bytes");
  expect_error("nocolon", "has no 'name:'");
}

TEST(Ulog, DetectsCircularNesting) {
  UlogWriter w;
  w.Format("a:uint64_t timestamp;b x;");
  w.Format("b:a y;");
  w.Subscribe(0, 0, "a");
  UlogReadOptions strict;
  strict.resync_on_corruption = false;
  EXPECT_THROW(Parse(w.bytes(), strict), UlogError);
}

TEST(Ulog, UndoesWrapAroundsOfNarrowTimestamps) {
  UlogWriter w;
  w.FormatAndSubscribe({"t16:uint16_t timestamp;float v;", "t8:uint8_t timestamp;float v;"});
  for (std::uint16_t t : {65000, 65500, 200, 900}) w.Data(0, Packer().Add(t).Add(1.0f).bytes());
  for (std::uint8_t t : {250, 5}) w.Data(1, Packer().Add(t).Add(1.0f).bytes());
  const Ulog log = Parse(w.bytes());
  EXPECT_EQ(log.Topic("t16").timestamps_us(), (std::vector<std::uint64_t>{65000, 65500, 65736, 66436}));
  EXPECT_EQ(log.Topic("t8").timestamps_us(), (std::vector<std::uint64_t>{250000, 261000}));
  EXPECT_EQ(log.Topic("t16").non_monotonic_count(), 0u);
}

TEST(Ulog, CountsTimestampsThatGoBackwards) {
  UlogWriter w;
  w.FormatAndSubscribe({"t:uint64_t timestamp;float v;"});
  for (std::uint64_t t : {10, 30, 20}) w.Data(0, Packer().Add(t).Add(1.0f).bytes());
  const Ulog log = Parse(w.bytes());
  EXPECT_EQ(log.Topic("t").non_monotonic_count(), 1u);
  ASSERT_EQ(log.warnings().size(), 1u);
  EXPECT_NE(log.warnings()[0].text.find("go backwards"), std::string::npos);
}

TEST(Ulog, IgnoresUnknownMessageTypesWithAWarning) {
  UlogWriter w;
  WriteDefinitions(w);
  w.Message('Z', {1, 2, 3});
  const Ulog log = Parse(w.bytes());
  ASSERT_EQ(log.warnings().size(), 1u);
  EXPECT_NE(log.warnings()[0].text.find("unknown message type 'Z'"), std::string::npos);
  ExpectBytesAccountedFor(log);
}

TEST(Ulog, RejectsFilesThatAreNotULog) {
  const std::vector<std::uint8_t> short_file{0x55, 0x4c};
  EXPECT_THROW(Parse(short_file), UlogError);
  std::vector<std::uint8_t> not_ulog(64, 'x');
  try {
    Parse(not_ulog);
    FAIL();
  } catch (const UlogError& e) {
    EXPECT_NE(std::string(e.what()).find("not a ULog file"), std::string::npos);
  }
  EXPECT_THROW(ReadUlogFile("/nonexistent/file.ulg"), UlogError);
}

// Every prefix of a valid file reads (a partial final message is dropped) and every
// single-byte change either reads or throws UlogError: never anything else.
TEST(Ulog, EveryTruncationAndByteFlipGivesAValueOrAUlogError) {
  const auto bytes = CraftedLog();
  for (std::size_t n = 16; n <= bytes.size(); ++n) {
    std::vector<std::uint8_t> prefix(bytes.begin(), bytes.begin() + n);
    const Ulog log = Parse(prefix);
    ExpectBytesAccountedFor(log);
  }
  std::size_t errors = 0;
  for (std::size_t i = 0; i < bytes.size(); ++i) {
    for (std::uint8_t x : {0x01, 0x80, 0xff}) {
      auto changed = bytes;
      changed[i] ^= x;
      try {
        const Ulog log = Parse(changed);
        ExpectBytesAccountedFor(log);
      } catch (const UlogError&) {
        ++errors;
      }
    }
  }
  EXPECT_GT(errors, 0u);
}


TEST(Ulog, ATopicLoggedOnceDoesNotStretchTheDuration) {
  UlogWriter w;
  w.FormatAndSubscribe({"t:uint64_t timestamp;float v;", "mission:uint64_t timestamp;"});
  for (std::uint64_t t : {1100000, 1200000}) w.Data(0, Packer().Add(t).Add(1.0f).bytes());
  w.Data(1, Packer().Add(std::uint64_t{900000000}).bytes());
  w.Dropout(10);
  const Ulog log = Parse(w.bytes());
  EXPECT_EQ(log.last_time_us(), 1200000u);
  EXPECT_NEAR(log.duration_s(), 0.2, 1e-12);
  // The dropout takes the time of the data message before it.
  EXPECT_EQ(log.dropouts()[0].timestamp_us, 900000000u);
}

}  // namespace
}  // namespace capsule::sysid
