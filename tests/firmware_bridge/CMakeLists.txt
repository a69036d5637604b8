capsule_add_gtest(firmware_bridge_codec_test
  SOURCES codec_test.cc
  DEPS capsule::firmware_bridge
  LABELS firmware_bridge)
capsule_add_gtest(firmware_bridge_test
  SOURCES bridge_test.cc
  DEPS capsule::firmware_bridge
  LABELS firmware_bridge)
capsule_add_gtest(firmware_bridge_end_to_end_test
  SOURCES end_to_end_test.cc
  DEPS capsule::firmware_bridge capsule::robot Threads::Threads
  LABELS firmware_bridge)
