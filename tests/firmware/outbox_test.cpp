// The outbox (outbox.h): first in, first out; a full ring drops its oldest
// message; long STATUSTEXTs go out in chunks with an id of their own.

#include "ugv/firmware/outbox.h"

#include <gtest/gtest.h>

#include <chrono>
#include <string>
#include <thread>
#include <variant>

namespace ugv::firmware {
namespace {

namespace mav = ugv::mavlink;

mav::CommandAck Ack(std::uint16_t command) {
  mav::CommandAck a;
  a.command = command;
  return a;
}

std::vector<mav::Message> Drain(Outbox& o) {
  std::vector<mav::Message> out;
  for (mav::Message m; o.Pop(m);) out.push_back(m);
  return out;
}

TEST(Outbox, MessagesComeOutInTheOrderTheyWentIn) {
  Outbox o;
  mav::Message m;
  EXPECT_FALSE(o.Pop(m));
  for (std::uint16_t i = 1; i <= 3; ++i) o.Push(Ack(i));
  const auto out = Drain(o);
  ASSERT_EQ(out.size(), 3u);
  for (std::uint16_t i = 0; i < 3; ++i) EXPECT_EQ(std::get<mav::CommandAck>(out[i]).command, i + 1);
  EXPECT_FALSE(o.Pop(m));
}

TEST(Outbox, AFullOutboxDropsItsOldestMessage) {
  Outbox o;
  const std::size_t n = kOutboxCapacity + 3;
  for (std::size_t i = 0; i < n; ++i) o.Push(Ack(static_cast<std::uint16_t>(i)));
  const auto out = Drain(o);
  ASSERT_EQ(out.size(), kOutboxCapacity);
  EXPECT_EQ(std::get<mav::CommandAck>(out.front()).command, 3);
  EXPECT_EQ(std::get<mav::CommandAck>(out.back()).command, n - 1);
}

TEST(Outbox, AShortTextIsOneStatustextWithoutAnId) {
  Outbox o;
  o.Status(mav::kSeverityWarning, std::string(50, 'a'));
  const auto out = Drain(o);
  ASSERT_EQ(out.size(), 1u);
  const auto& st = std::get<mav::Statustext>(out[0]);
  EXPECT_EQ(st.severity, mav::kSeverityWarning);
  EXPECT_EQ(st.id, 0);
  EXPECT_EQ(st.view(), std::string(50, 'a'));
}

TEST(Outbox, ALongTextGoesOutInChunksAndEachTextHasANewId) {
  Outbox o;
  const std::string text(120, 'x');
  o.Status(mav::kSeverityInfo, text);
  o.Status(mav::kSeverityInfo, text);
  const auto out = Drain(o);
  ASSERT_EQ(out.size(), 6u);  // 120 characters and the NUL: 3 chunks each
  std::string whole;
  for (int i = 0; i < 3; ++i) {
    const auto& st = std::get<mav::Statustext>(out[static_cast<std::size_t>(i)]);
    EXPECT_EQ(st.chunk_seq, i);
    whole += st.view();
  }
  EXPECT_EQ(whole, text);
  const auto id1 = std::get<mav::Statustext>(out[0]).id, id2 = std::get<mav::Statustext>(out[3]).id;
  EXPECT_NE(id1, 0);
  EXPECT_NE(id2, 0);
  EXPECT_NE(id1, id2);
  EXPECT_EQ(std::get<mav::Statustext>(out[2]).id, id1);
}

TEST(Outbox, AVeryLongTextIsCutToTheMostChunks) {
  Outbox o;
  o.Status(mav::kSeverityInfo, std::string(2000, 'y'));
  const auto out = Drain(o);
  ASSERT_EQ(out.size(), Outbox::kMaxStatusChunks);
  EXPECT_TRUE(std::get<mav::Statustext>(out.back()).view().ends_with("..."));
}

TEST(Outbox, APushOrAWakeEndsTheSendersWait) {
  Outbox o;
  const auto t0 = std::chrono::steady_clock::now();
  std::thread pusher([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    o.Push(Ack(1));
  });
  o.WaitFor(5'000'000);
  pusher.join();
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(2));
  o.Wake();
  o.WaitFor(5'000'000);  // pending: returns at once
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(2));
}

}  // namespace
}  // namespace ugv::firmware
