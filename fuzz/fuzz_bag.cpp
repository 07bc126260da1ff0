// Fuzz target: the ROS 1 bag import (ImportRosbag: ROS's bag library for the
// records, the project's bounded decoder for the messages of the command, wheel
// and state topics, then the join into experiments). The input is the bag file;
// it is read once with the bag's receive times and once with header stamps.
// Seeds (fuzz/corpus/bag/): a small valid bag written by tests/rosbag's writer,
// and the same bag with one JointState array length changed; refreshed with
// UGV_FUZZ_BAG_SEEDS=fuzz/corpus/bag build/bin/test_rosbag --gtest_filter='BagDecode.*'.

#include <cstddef>
#include <cstdint>

#include "fuzz_util.h"
#include "ugv/rosbag/bag_import.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = ugv::fuzz::WriteScratch("input.bag", data, size);
  for (const bool header_stamps : {false, true}) {
    ugv::fuzz::Expect("ImportRosbag", [&] {
      ugv::RosbagImportOptions o;
      o.header_stamps = header_stamps;
      ugv::ImportRosbag(path, o);
    });
  }
  return 0;
}
