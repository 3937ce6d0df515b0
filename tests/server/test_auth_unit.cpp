// Unit tests of the client-facing pieces without sockets: the key table (parsing,
// hashing, roles, limits), bearer tokens, the token bucket on an injected
// clock, per-client counters, the round-robin thread budget and the prepare pool.
#include <gtest/gtest.h>
#include <sys/resource.h>

#include <atomic>
#include <chrono>
#include <mutex>
#include <thread>
#include <vector>

#include "heatgeo/server/api_error.h"
#include "heatgeo/server/auth.h"
#include "heatgeo/server/domain_error.h"
#include "heatgeo/server/fairness.h"
#include "heatgeo/server/quota.h"
#include "wait_until.h"

namespace heatgeo::server {
namespace {

using namespace std::chrono_literals;
using test::waitUntil;

TEST(Sha256, KnownVector) {
  // FIPS 180-2, appendix B.1.
  EXPECT_EQ(sha256Hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
}

TEST(BearerToken, SchemeAndSpaces) {
  EXPECT_EQ(bearerToken("Bearer hg_abc"), "hg_abc");
  EXPECT_EQ(bearerToken("bEaReR   hg_abc  "), "hg_abc");
  EXPECT_FALSE(bearerToken("Bearer"));
  EXPECT_FALSE(bearerToken("Bearer    "));
  EXPECT_FALSE(bearerToken("Basic hg_abc"));
  EXPECT_FALSE(bearerToken("hg_abc"));
}

TEST(ClientName, Rule) {
  EXPECT_TRUE(isValidClientName("acme"));
  EXPECT_TRUE(isValidClientName("a.b-c_d9"));
  EXPECT_FALSE(isValidClientName(""));
  EXPECT_FALSE(isValidClientName("_local"));
  EXPECT_FALSE(isValidClientName("../x"));
  EXPECT_FALSE(isValidClientName("a/b"));
  EXPECT_FALSE(isValidClientName(std::string(65, 'a')));
}

TEST(KeyTable, AuthenticatesByHashWithRolesAndLimits) {
  ClientLimits builtin;
  builtin.max_meshes = 1000;
  builtin.requests_per_second = 100;
  const std::string doc = R"({
    "clients": [
      {"name": "acme", "key_sha256": ")" +
                          sha256Hex("k-read") + R"(", "role": "read"},
      {"name": "acme", "key_sha256": ")" +
                          sha256Hex("k-write") + R"(", "role": "write"},
      {"name": "ops", "key_sha256": ")" +
                          sha256Hex("k-admin") + R"(", "role": "admin"}],
    "defaults": {"max_meshes": 10},
    "limits": {"acme": {"max_vertices": 5000, "burst": 3}}})";
  const auto table = KeyTable::parse(doc, builtin);
  EXPECT_EQ(table->keys(), 3u);
  EXPECT_EQ(table->clients(), 2u);
  const auto r = table->authenticate("k-read");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->name, "acme");
  EXPECT_EQ(r->role, Role::kRead);
  EXPECT_EQ(r->limits.max_vertices, 5000u);
  EXPECT_EQ(r->limits.max_meshes, 10u);             // from "defaults"
  EXPECT_EQ(r->limits.requests_per_second, 100.0);  // built in
  EXPECT_EQ(r->limits.burst, 3.0);
  EXPECT_EQ(table->authenticate("k-write")->role, Role::kWrite);
  const auto a = table->authenticate("k-admin");
  EXPECT_EQ(a->role, Role::kAdmin);
  EXPECT_EQ(a->limits.max_vertices, 0u);
  EXPECT_FALSE(table->authenticate("k-read "));
  EXPECT_FALSE(table->authenticate(""));
  EXPECT_FALSE(table->authenticate(sha256Hex("k-read")));  // the hash is not the key
  // Uppercase hex is accepted; the default role is read.
  const auto up =
      KeyTable::parse(R"({"clients": [{"name": "x", "key_sha256": ")" +
                          [] {
                            std::string h = sha256Hex("k");
                            for (auto& c : h)
                              c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
                            return h;
                          }() +
                          R"("}]})",
                      builtin);
  EXPECT_EQ(up->authenticate("k")->role, Role::kRead);
}

TEST(KeyTable, RejectsMistakes) {
  const std::string h = sha256Hex("k");
  const std::vector<std::string> bad{
      "[]",
      "{}",
      R"({"clients": {}})",
      R"({"clients": [], "extra": 1})",
      R"({"clients": [{"name": "a", "key_sha256": ")" + h + R"(", "role": "owner"}]})",
      R"({"clients": [{"name": "a", "key_sha256": ")" + h.substr(1) + R"("}]})",
      R"({"clients": [{"name": "a", "key_sha256": ")" + h.substr(1) + R"(g"}]})",
      R"({"clients": [{"name": "", "key_sha256": ")" + h + R"("}]})",
      R"({"clients": [{"name": "a", "key": "plain"}]})",
      R"({"clients": [{"name": "a", "key_sha256": ")" + h + R"("}, {"name": "b", "key_sha256": ")" +
          h + R"("}]})",
      R"({"clients": [{"name": "a", "key_sha256": ")" + h + R"("}], "limits": {"b": {}}})",
      R"({"clients": [{"name": "a", "key_sha256": ")" + h +
          R"("}], "limits": {"a": {"max_meshes": -1}}})",
      R"({"clients": [{"name": "a", "key_sha256": ")" + h +
          R"("}], "defaults": {"max_meshes": 1.5}})",
      R"({"clients": [{"name": "a", "key_sha256": ")" + h + R"("}], "defaults": {"rate": 1}})",
  };
  for (const auto& doc : bad) {
    EXPECT_THROW(KeyTable::parse(doc, {}), std::runtime_error) << doc;
  }
}

TEST(RateLimiter, TokenBucketOnAnInjectedClock) {
  RateLimiter rl;
  const auto t0 = RateLimiter::Clock::now();
  // 2 per second, bucket of 3: three at once, then one per 0.5 s.
  for (int i = 0; i < 3; ++i) EXPECT_FALSE(rl.take("a", 2, 3, t0)) << i;
  const auto wait = rl.take("a", 2, 3, t0);
  ASSERT_TRUE(wait);
  EXPECT_NEAR(*wait, 0.5, 1e-9);
  EXPECT_TRUE(rl.take("a", 2, 3, t0 + 400ms));
  EXPECT_FALSE(rl.take("a", 2, 3, t0 + 600ms));
  // Buckets are per client; the bucket never holds more than `burst`.
  EXPECT_FALSE(rl.take("b", 2, 3, t0));
  int granted = 0;
  for (int i = 0; i < 10; ++i) granted += rl.take("a", 2, 3, t0 + 100s) ? 0 : 1;
  EXPECT_EQ(granted, 3);
  // rate 0: unlimited.
  for (int i = 0; i < 1000; ++i) ASSERT_FALSE(rl.take("c", 0, 0, t0));
  // burst 0: max(1, rate).
  EXPECT_FALSE(rl.take("d", 0.5, 0, t0));
  EXPECT_NEAR(*rl.take("d", 0.5, 0, t0), 2.0, 1e-9);
}

TEST(ClientCounters, BoundPerClient) {
  ClientCounters c;
  EXPECT_TRUE(c.tryEnter("a", 2));
  EXPECT_TRUE(c.tryEnter("a", 2));
  EXPECT_FALSE(c.tryEnter("a", 2));
  EXPECT_TRUE(c.tryEnter("b", 2));
  c.leave("a");
  EXPECT_TRUE(c.tryEnter("a", 2));
  EXPECT_EQ(c.current("a"), 2u);
  for (int i = 0; i < 100; ++i) EXPECT_TRUE(c.tryEnter("z", 0));
}

TEST(FairQueue, RoundRobinOverKeys) {
  FairQueue<int> q;
  for (int i = 0; i < 4; ++i) q.push("flood", i);
  q.push("victim", 100);
  q.push("other", 200);
  std::vector<int> order;
  while (!q.empty()) order.push_back(q.pop());
  // The victim's one item comes second, not after the flooder's four.
  EXPECT_EQ(order, (std::vector<int>{0, 100, 200, 1, 2, 3}));
  q.push("a", 1);
  q.push("a", 2);
  q.push("b", 3);
  EXPECT_TRUE(q.remove("a", 1));
  EXPECT_FALSE(q.remove("a", 1));
  EXPECT_TRUE(q.remove("b", 3));
  EXPECT_EQ(q.size(), 1u);
  EXPECT_EQ(q.pop(), 2);
}

TEST(ThreadBudget, ClientsTakeTurns) {
  ThreadBudget budget(1, 100);
  const auto far = ThreadBudget::Clock::now() + 30s;
  ASSERT_EQ(budget.acquire("holder", 1, far), 1u);
  std::mutex m;
  std::vector<std::string> order;
  std::vector<std::thread> threads;
  auto waiter = [&](std::string key) {
    threads.emplace_back([&, key] {
      ASSERT_EQ(budget.acquire(key, 1, far), 1u);
      {
        std::lock_guard lock(m);
        order.push_back(key);
      }
      budget.release(1);
    });
    // Queue in a known order.
    ASSERT_TRUE(waitUntil([&] { return budget.waiting() >= threads.size(); }))
        << key << " never queued for the budget";
  };
  for (int i = 0; i < 3; ++i) waiter("flood");
  waiter("victim");
  budget.release(1);
  for (auto& t : threads) t.join();
  EXPECT_EQ(order, (std::vector<std::string>{"flood", "victim", "flood", "flood"}));
  EXPECT_EQ(budget.inUse(), 0u);
  // Bounded queue and deadline.
  ThreadBudget none(1, 0);
  ASSERT_EQ(none.acquire("a", 1, far), 1u);
  EXPECT_EQ(none.acquire("b", 1, far), 0u);
  ThreadBudget one(1, 1);
  ASSERT_EQ(one.acquire("a", 1, far), 1u);
  EXPECT_EQ(one.acquire("b", 1, ThreadBudget::Clock::now() + 20ms), 0u);
  EXPECT_EQ(one.waiting(), 0u);
  one.release(1);
  EXPECT_EQ(one.inUse(), 0u);
}

TEST(PreparePool, RunsLowPriorityRethrowsAndBoundsTheQueue) {
  PreparePool pool(1, 1, 5);
  const auto far = PreparePool::Clock::now() + 30s;
  int nice_seen = -100;
  pool.run(
      "a", [&] { nice_seen = ::getpriority(PRIO_PROCESS, 0); }, far);
  // getpriority(PRIO_PROCESS, 0) reads the calling thread's nice on Linux.
  EXPECT_EQ(nice_seen, ::getpriority(PRIO_PROCESS, 0) + 5);
  EXPECT_THROW(pool.run(
                   "a", [] { throw std::runtime_error("boom"); }, far),
               std::runtime_error);
  // Work may not queue more work on its own pool: it would wait for the
  // thread it runs on.
  bool inner = false;
  EXPECT_THROW(pool.run(
                   "a",
                   [&] {
                     pool.run(
                         "a", [&] { inner = true; }, far);
                   },
                   far),
               std::logic_error);
  EXPECT_FALSE(inner);

  std::atomic<bool> release{false};
  std::atomic<bool> started{false};
  std::thread busy([&] {
    pool.run(
        "a",
        [&] {
          started = true;
          // Holds the pool's only thread until the queue checks are done.
          EXPECT_TRUE(waitUntil([&] { return release.load(); })) << "never released";
        },
        far);
  });
  ASSERT_TRUE(waitUntil([&] { return started.load(); })) << "the first run never started";
  std::thread queued([&] {
    pool.run(
        "b", [] {}, far);
  });
  ASSERT_TRUE(waitUntil([&] { return pool.queued() >= 1; })) << "the second run never queued";
  try {
    pool.run(
        "c", [] {}, far);  // the queue holds one
    ADD_FAILURE() << "no 503";
  } catch (const DomainError& e) {
    EXPECT_EQ(e.fault(), Fault::kBusy);
  }
  release = true;
  busy.join();
  queued.join();
  EXPECT_EQ(pool.running(), 0u);

  // A deadline that passes while queued drops the work.
  PreparePool slow(1, 4, 0);
  std::atomic<bool> go{false};
  started = false;
  std::thread holder([&] {
    slow.run(
        "a",
        [&] {
          started = true;
          EXPECT_TRUE(waitUntil([&] { return go.load(); })) << "never released";
        },
        far);
  });
  ASSERT_TRUE(waitUntil([&] { return started.load(); })) << "the holder never started";
  bool ran = false;
  EXPECT_THROW(slow.run(
                   "b", [&] { ran = true; }, PreparePool::Clock::now() + 20ms),
               DomainError);
  go = true;
  holder.join();
  EXPECT_FALSE(ran);
  EXPECT_EQ(slow.queued(), 0u);
}

}  // namespace
}  // namespace heatgeo::server
