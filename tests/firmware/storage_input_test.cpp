// The storage directory's reads follow the input-file policy (core/files.h): a
// name that is not a regular file, such as a FIFO made in the directory, is
// refused without blocking the reader (by type before it is opened, and the
// open itself does not block).

#include <gtest/gtest.h>
#include <sys/stat.h>

#include <string>

#include "rig.h"
#include "ugv/firmware/host/posix_hal.h"

namespace ugv::firmware {
namespace {

TEST(DirectoryStorageInput, AFifoIsRefusedWithoutBlocking) {
  const std::string dir = testing::TempDir("storage_fifo");
  host::DirectoryStorage storage(dir);
  std::string why;
  ASSERT_TRUE(storage.Mount(&why)) << why;
  ASSERT_EQ(::mkfifo((dir + "/fifo.csv").c_str(), 0600), 0);
  std::string content;
  EXPECT_FALSE(storage.ReadFile("fifo.csv", &content, &why));  // returning is the check
  EXPECT_EQ(why, "not a regular file");
  ASSERT_TRUE(storage.WriteFileAtomic("plain.csv", "a\n"));
  EXPECT_TRUE(storage.ReadFile("plain.csv", &content, &why));
  EXPECT_EQ(content, "a\n");
}

}  // namespace
}  // namespace ugv::firmware
