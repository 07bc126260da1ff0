// Corrupt bags (rosbag/bag_records.cpp, bag_reader.cpp): every record length is
// checked against the file, and every length a message's decoder reads against
// the bytes left in its record, before anything is allocated, so
// one changed byte gives "corrupt message at offset ..." naming the bag and the
// topic instead of sizing an array to billions of elements; a bag path that is
// not a regular file is refused by type (a directory, a FIFO that would block).
// With UGV_FUZZ_BAG_SEEDS=DIR set, the valid and the corrupted bag are also
// written to DIR (the seeds of fuzz/fuzz_bag.cpp, fuzz/corpus/bag/).

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>

#include "../cli/cli_util.h"
#include "bag_writer.h"
#include "ugv/core/error.h"
#include "ugv/rosbag/bag_import.h"

namespace ugv {
namespace {

namespace fs = std::filesystem;
using test::BagSpec;
using test::kBagStart_s;
using ::testing::HasSubstr;
using namespace ugv::testing_cli;

// 3 s of commands and wheel speeds at 10 Hz: a small bag (17 KB) that imports.
BagSpec SmallDrive() {
  BagSpec s;
  for (int k = 0; k < 30; ++k) s.commands.push_back({kBagStart_s + 0.05 + 0.1 * k, 4000, -2000});
  for (int j = 0; j <= 30; ++j) s.wheels.push_back({kBagStart_s + 0.1 * j, 1.0, -1.0});
  return s;
}

std::string ReadBytes(const fs::path& p) { return Slurp(p); }

void WriteBytes(const fs::path& p, const std::string& bytes) {
  std::ofstream(p, std::ios::binary) << bytes;
}

// The bag with byte 3 (the most significant) of the first JointState's velocity
// count set to 0x40: 2 + 0x40000000 elements, 8.6 GB of doubles. The JointState
// holds name = {right_sprocket, left_sprocket}, no positions, two velocities.
std::string CorruptVelocityCount(std::string bag) {
  const std::string left("\x0d\x00\x00\x00left_sprocket", 17);
  const std::size_t at = bag.find(left);
  EXPECT_NE(at, std::string::npos);
  const std::size_t count = at + left.size() + 4;  // after the empty position array
  EXPECT_EQ(bag.substr(count, 4), std::string("\x02\x00\x00\x00", 4));
  bag[count + 3] = '\x40';
  return bag;
}

class BagDecode : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = Scratch(::testing::UnitTest::GetInstance()->current_test_info()->name());
    good_ = dir_ / "drive.bag";
    test::WriteBag(good_.string(), SmallDrive());
    corrupt_ = dir_ / "corrupt.bag";
    WriteBytes(corrupt_, CorruptVelocityCount(ReadBytes(good_)));
    if (const char* seeds = std::getenv("UGV_FUZZ_BAG_SEEDS")) {
      fs::create_directories(seeds);
      fs::copy_file(good_, fs::path(seeds) / "small_drive.bag",
                    fs::copy_options::overwrite_existing);
      fs::copy_file(corrupt_, fs::path(seeds) / "corrupt_velocity_count.bag",
                    fs::copy_options::overwrite_existing);
    }
  }
  fs::path dir_, good_, corrupt_;
  RosbagImportOptions defaults_;
};

TEST_F(BagDecode, TheUncorruptedBagImports) {
  const FirmwareLogImport r = ImportRosbag(good_.string(), defaults_);
  ASSERT_EQ(r.experiments.size(), 1u);
  EXPECT_GE(r.experiments[0].time_s.size(), 25u);
}

TEST_F(BagDecode, AnArrayLengthPastTheRecordIsACorruptMessageAtItsOffset) {
  try {
    ImportRosbag(corrupt_.string(), defaults_);
    FAIL() << "the corrupt bag was imported";
  } catch (const InputError& e) {
    // Header 4 + 8 + 4 (empty frame), names 4 + 18 + 17, positions 4: the count at 59.
    EXPECT_THAT(e.what(), HasSubstr(corrupt_.string() + ": message 1 on /wheel_speeds"));
    EXPECT_THAT(e.what(), HasSubstr("corrupt message at offset 59 of its "));
    EXPECT_THAT(e.what(), HasSubstr("an array of 1073741826 elements (8 bytes each at least)"));
  }
}

TEST_F(BagDecode, AStringCountPastTheRecordIsRefusedToo) {
  std::string bag = ReadBytes(good_);
  const std::string names("\x02\x00\x00\x00\x0e\x00\x00\x00right_sprocket", 22);
  const std::size_t at = bag.find(names);
  ASSERT_NE(at, std::string::npos);
  bag[at + 3] = '\x7f';  // 2^31 names of 32 bytes each once
  WriteBytes(corrupt_, bag);
  try {
    ImportRosbag(corrupt_.string(), defaults_);
    FAIL() << "the corrupt bag was imported";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("corrupt message at offset 16 of its "));
    EXPECT_THAT(e.what(), HasSubstr("(4 bytes each at least)"));
  }
}

std::uint32_t U32(const std::string& b, std::size_t at) {
  std::uint32_t v = 0;
  std::memcpy(&v, b.data() + at, 4);
  return v;
}

// ROS's bag library sizes its buffers from the records' lengths: they are checked
// against the file first (rosbag/bag_records.h).
TEST_F(BagDecode, ARecordLengthPastTheFileIsACorruptBagAtItsOffset) {
  std::string bag = ReadBytes(good_);
  // The record after the bag header (a chunk): its header length's top byte.
  const std::size_t header_len = U32(bag, 13);
  const std::size_t next = 13 + 4 + header_len + 4 + U32(bag, 13 + 4 + header_len);
  ASSERT_LT(next + 4, bag.size());
  bag[next + 3] = '\x40';
  WriteBytes(corrupt_, bag);
  try {
    ImportRosbag(corrupt_.string(), defaults_);
    FAIL() << "the corrupt bag was imported";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr(corrupt_.string() + ": corrupt bag: the record at byte " +
                                    std::to_string(next) + " claims a "));
  }
  bag = ReadBytes(good_);
  bag[6] = 'X';  // "#ROSBAX V2.0": the library would read on
  WriteBytes(corrupt_, bag);
  try {
    ImportRosbag(corrupt_.string(), defaults_);
    FAIL() << "the corrupt bag was imported";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("not a readable ROS 1 bag (it does not start with"));
  }
}

// The command under a 1 GiB address-space limit: the 8.6 GB array is never allocated.
TEST_F(BagDecode, TheCommandStaysWithinAMemoryLimit) {
  if (kAddressSanitizer) GTEST_SKIP() << "the sanitizer's shadow memory needs more address space";
  const fs::path out = dir_ / "dataset";
  const std::string cmd = "ulimit -v 1048576 && " + std::string(UGV_BIN_DIR) +
                          "/ugv import rosbag " + corrupt_.string() + " --out " + out.string() +
                          " >" + (dir_ / "out").string() + " 2>" + (dir_ / "err").string();
  const int status = DecodeStatus(std::system(cmd.c_str()));
  const std::string err = Slurp(dir_ / "err");
  EXPECT_EQ(status, 1) << err;
  EXPECT_EQ(Lines(err), 1) << err;
  EXPECT_THAT(err, HasSubstr("ugv import: error: " + corrupt_.string()));
  EXPECT_THAT(err, HasSubstr("corrupt message at offset 59"));
  EXPECT_FALSE(fs::exists(out / "dataset.yaml"));
}

TEST_F(BagDecode, ABagPathThatIsNotARegularFileIsRefusedByType) {
  const fs::path out = dir_ / "dataset";
  const Result d = RunUgv("import rosbag " + dir_.string() + " --out " + out.string());
  EXPECT_EQ(d.status, 1) << d.err;
  EXPECT_EQ(Lines(d.err), 1) << d.err;
  EXPECT_THAT(d.err, HasSubstr(dir_.string() +
                               ": is a directory, not a regular file (a ROS 1 bag must be one)"));
  const fs::path fifo = dir_ / "fifo.bag";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  UgvProcess p({"import", "rosbag", fifo.string(), "--out", out.string()}, dir_);
  EXPECT_EQ(p.Wait(20.0), 1) << p.err();
  EXPECT_THAT(p.err(), HasSubstr("fifo.bag: is a FIFO, not a regular file"));
  EXPECT_FALSE(fs::exists(out / "dataset.yaml"));
}

}  // namespace
}  // namespace ugv
