// The pieces of asynchronous uploads without a server: the Prefer header,
// the preparation status board, and background jobs.
#include <gtest/gtest.h>

#include <atomic>
#include <latch>
#include <new>
#include <stdexcept>

#include "heatgeo/error.h"
#include "heatgeo/server/background_jobs.h"
#include "heatgeo/server/domain_error.h"
#include "heatgeo/server/http_types.h"
#include "heatgeo/server/prepare_status.h"
#include "heatgeo/server/requests.h"

namespace heatgeo::server {
namespace {

bool asksAsync(const char* prefer) {
  HttpRequest req;
  req.method = "POST";
  req.path = "/v1/meshes";
  req.body = "OFF";
  if (prefer != nullptr) req.headers["prefer"] = prefer;
  return parseUploadRequest(req).respond_async;
}

TEST(PreferHeader, RespondAsyncAmongPreferences) {
  EXPECT_FALSE(asksAsync(nullptr));
  EXPECT_TRUE(asksAsync("respond-async"));
  EXPECT_TRUE(asksAsync("Respond-Async"));
  EXPECT_TRUE(asksAsync("return=minimal, respond-async, wait=10"));
  EXPECT_TRUE(asksAsync("  respond-async ; foo=bar"));
  EXPECT_FALSE(asksAsync("return=minimal"));
  EXPECT_FALSE(asksAsync("respond-asynchronously"));
  EXPECT_FALSE(asksAsync(""));
}

TEST(PrepareStatusBoard, PreparingThenClearedOrFailed) {
  PrepareStatusBoard board;
  EXPECT_EQ(board.get("a").state, PrepareStatusBoard::State::kReady);
  board.update("a", "queued", 0.0);
  board.update("a", "analysis", 0.4);
  board.update("a", "factorization", 0.3);  // never lowered while it runs
  auto s = board.get("a");
  EXPECT_EQ(s.state, PrepareStatusBoard::State::kPreparing);
  EXPECT_EQ(s.phase, "factorization");
  EXPECT_EQ(s.progress, 0.4);
  const int retry = board.retryAfterSeconds("a");
  EXPECT_GE(retry, 1);
  EXPECT_LE(retry, 60);
  board.clear("a");
  EXPECT_EQ(board.get("a").state, PrepareStatusBoard::State::kReady);
  EXPECT_EQ(board.retryAfterSeconds("a"), 1);

  board.fail("b", std::make_exception_ptr(core::Error(core::ErrorCode::kSolverFailure, "x")));
  EXPECT_EQ(board.get("b").state, PrepareStatusBoard::State::kFailed);
  EXPECT_FALSE(board.get("b").transient);
  EXPECT_TRUE(board.stickyFailure("b"));
  // A new preparation starts from 0 again.
  board.update("b", "reading", 0.0);
  EXPECT_EQ(board.get("b").state, PrepareStatusBoard::State::kPreparing);
  EXPECT_FALSE(board.stickyFailure("b"));
}

TEST(PrepareStatusBoard, PassingFailuresAreNotSticky) {
  PrepareStatusBoard board;
  board.fail("busy", std::make_exception_ptr(DomainError(Fault::kBusy, "full")));
  board.fail("oom", std::make_exception_ptr(std::bad_alloc()));
  board.fail("damaged", std::make_exception_ptr(DomainError(Fault::kStoredMeshCorrupt, "x")));
  board.fail("big", std::make_exception_ptr(DomainError(Fault::kTooLarge, "too large")));
  board.fail("bad", std::make_exception_ptr(core::Error(core::ErrorCode::kInvalidMesh, "x")));
  EXPECT_TRUE(board.get("busy").transient);
  EXPECT_TRUE(board.get("oom").transient);
  EXPECT_FALSE(board.stickyFailure("busy"));
  EXPECT_FALSE(board.stickyFailure("damaged"));
  EXPECT_TRUE(board.stickyFailure("big"));
  EXPECT_TRUE(board.stickyFailure("bad"));
}

TEST(BackgroundJobs, RunConcurrentlyAndAreWaitedForAtDestruction) {
  std::atomic<int> ran{0};
  std::latch started(2);
  std::latch release(1);
  {
    BackgroundJobs jobs;
    for (int i = 0; i < 2; ++i) {
      jobs.start([&] {
        started.count_down();
        release.wait();
        ++ran;
      });
    }
    started.wait();
    EXPECT_EQ(jobs.running(), 2u);
    jobs.start([] { throw std::runtime_error("dropped, logged"); });
    release.count_down();
  }  // the destructor joins every job
  EXPECT_EQ(ran.load(), 2);
}

}  // namespace
}  // namespace heatgeo::server
