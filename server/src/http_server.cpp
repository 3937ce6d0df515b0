// The only translation unit that includes httplib.h: the server, which moves
// bytes between cpp-httplib 0.11.4 and Service, and the client that asks the
// balancer to have a mesh prepared by its owner (placement.h). The server
// closes that version's gaps itself:
//  - body limits hold for chunked bodies and bodies without Content-Length
//    (counted while streaming through the ContentReader, aborted when over);
//  - compressed bodies are decoded by httplib chunk by chunk, and the same
//    counter sees the decoded bytes, so a compression bomb stops at the limit;
//  - an exception never reaches the client (exception handler: generic 500,
//    detail logged once with the request ID);
//  - idle keep-alive and slow clients are bounded by read/keep-alive timeouts
//    and a worker pool sized for open connections, apart from the queries'
//    thread budget.
#include "heatgeo/server/http_server.h"

#include <fcntl.h>
#include <httplib.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <signal.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <thread>

#include "heatgeo/error.h"
#include "heatgeo/server/api_error.h"
#include "heatgeo/server/placement.h"
#include "heatgeo/server/service.h"

namespace heatgeo::server {

namespace {

std::string lowerCopy(std::string s) {
  for (char& ch : s) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  return s;
}

HttpRequest convert(const httplib::Request& req) {
  HttpRequest r;
  r.method = req.method;
  r.path = req.path;
  r.remote = req.remote_addr + ":" + std::to_string(req.remote_port);
  for (const auto& [name, value] : req.headers) {
    auto key = lowerCopy(name);
    auto [it, inserted] = r.headers.emplace(key, value);
    if (!inserted) it->second += ", " + value;
  }
  for (const auto& [name, value] : req.params) r.query.emplace(name, value);
  r.request_id = requestIdFor(r.header("x-request-id"));
  // Service::finish owns response compression (fast level, every type). Hide
  // Accept-Encoding from httplib so it does not gzip text and JSON a second
  // time. The Request is const only in the handler signature: httplib owns a
  // mutable object for the duration of the request.
  const_cast<httplib::Request&>(req).headers.erase("Accept-Encoding");
  return r;
}

// Moves the body: a 164k-vertex JSON field is ~3 MB, not worth copying.
void write(HttpResponse&& from, httplib::Response& to) {
  to.status = from.status;
  for (const auto& [name, value] : from.headers) to.set_header(name, value);
  if (!from.content_type.empty()) to.set_header("Content-Type", from.content_type);
  if (from.stream) {
    to.set_chunked_content_provider(
        from.content_type, [stream = std::move(from.stream)](size_t, httplib::DataSink& sink) {
          const bool ok = stream([&sink](std::string_view piece) {
            return piece.empty() || sink.write(piece.data(), piece.size());
          });
          if (ok) sink.done();
          return ok;
        });
    return;
  }
  to.body = std::move(from.body);
}

// Maps a status httplib produced on its own (bad request line, URI too long,
// declared length over the payload limit, undecodable encoding) to our codes.
ApiError fromLibraryStatus(int status) {
  switch (status) {
    case 413:
      return ApiError(413, core::errorCodeName(core::ErrorCode::kTooLarge),
                      "the request body is too large");
    case 414:
      return ApiError(414, core::errorCodeName(core::ErrorCode::kInvalidInput),
                      "the request URI is too long");
    case 415:
      return ApiError(415, codes::kUnsupportedEncoding, "unsupported Content-Encoding");
    case 404:
      return notFound("no such endpoint");
    default:
      if (status >= 500) {
        return ApiError(status, core::errorCodeName(core::ErrorCode::kInternal), "internal error");
      }
      return ApiError(status, core::errorCodeName(core::ErrorCode::kInvalidInput),
                      "malformed request");
  }
}

std::pair<time_t, time_t> secUsec(double seconds) {
  const auto sec = static_cast<time_t>(std::floor(seconds));
  const auto usec = static_cast<time_t>((seconds - static_cast<double>(sec)) * 1e6);
  return {sec, usec};
}

// cpp-httplib 0.11.4 listens with a backlog of 5: a burst of connections
// overflows it (drops, SYN cookies, resets). Its listening socket is a
// protected member, so a subclass can raise the backlog after binding.
// Base is httplib::Server, or httplib::SSLServer for --tls-cert/--tls-key.
template <class Base>
class Server : public Base {
 public:
  using Base::Base;
  void raiseBacklog(int backlog) { ::listen(this->svr_sock_, backlog); }
};

// The most body bytes read and dropped to answer a refused request.
constexpr std::uint64_t kDrainBytes = 1 << 20;

int g_signal_pipe[2] = {-1, -1};

extern "C" void onSignal(int sig) {
  const char byte = static_cast<char>(sig);
  [[maybe_unused]] auto n = ::write(g_signal_pipe[1], &byte, 1);  // async-signal-safe
}

// The next byte on the signal pipe (a signal number, or 0: listen() ended),
// or -1 when `timeout_s` passes first (negative: no timeout).
int nextSignal(double timeout_s) {
  using Clock = std::chrono::steady_clock;
  const auto deadline = Clock::now() + std::chrono::duration<double>(std::max(0.0, timeout_s));
  while (true) {
    int wait_ms = -1;
    if (timeout_s >= 0) {
      // Rounded up: a drain never ends before its period.
      const auto left = std::chrono::ceil<std::chrono::milliseconds>(deadline - Clock::now());
      wait_ms = static_cast<int>(std::max<std::int64_t>(0, left.count()));
    }
    pollfd p{g_signal_pipe[0], POLLIN, 0};
    const int r = ::poll(&p, 1, wait_ms);
    if (r < 0 && errno == EINTR) continue;
    if (r == 0 && timeout_s >= 0 && Clock::now() < deadline) continue;
    if (r <= 0) return -1;
    char sig = 0;
    const auto n = ::read(g_signal_pipe[0], &sig, 1);
    if (n < 0 && errno == EINTR) continue;
    return n == 1 ? sig : -1;
  }
}

template <class Base>
int serve(const Config& config, Service& service, Server<Base>& svr);

// The signal thread: SIGHUP reloads the keys; SIGTERM or SIGINT drains
// (not ready, still serving) for config.drain_seconds or until a second
// signal, then stops the listener and waits up to config.stop_timeout_s for
// the requests in flight; listen() ending on its own stops at once.
template <class Base>
void handleSignals(const Config& config, Service& service, Server<Base>& svr) {
  int sig = 0;
  while ((sig = nextSignal(-1)) == SIGHUP) {
    // The key table is swapped whole; requests in flight keep theirs.
    service.reloadKeys();
  }
  if (sig <= 0) {  // listen() ended on its own
    service.setDraining();
    svr.stop();
    return;
  }
  // The drain: not ready, still serving, until the period ends or a second
  // SIGTERM/SIGINT cuts it short.
  service.setDraining();
  spdlog::info("signal={} draining for {} s: /readyz answers 503, requests are served",
               sig == SIGTERM ? "SIGTERM" : "SIGINT", config.drain_seconds);
  // Waits `seconds` for listen() to end (0), a signal (>0) or neither (-1);
  // SIGHUP still reloads the keys on the way.
  const auto waitFor = [&](double seconds, bool stop_at_signal) {
    const auto start = std::chrono::steady_clock::now();
    while (true) {
      const std::chrono::duration<double> spent = std::chrono::steady_clock::now() - start;
      const int got = nextSignal(std::max(0.0, seconds - spent.count()));
      if (got == SIGHUP) {
        service.reloadKeys();
      } else if (got <= 0 || stop_at_signal) {
        return got;
      }
    }
  };
  const int next = waitFor(config.drain_seconds, true);
  spdlog::info("closing the listener, finishing requests in flight");
  svr.stop();
  if (next == 0) return;  // listen() had already ended
  if (waitFor(config.stop_timeout_s, false) < 0) {
    spdlog::error("requests still in flight after {} s: exiting", config.stop_timeout_s);
    spdlog::shutdown();
    std::_Exit(1);
  }
}

}  // namespace

// ---- the client half of upload placement (placement.h) ----

namespace {

class BalancerPlacement final : public Placement {
 public:
  BalancerPlacement(HttpEndpoint balancer, double timeout_s)
      : balancer_(std::move(balancer)), timeout_s_(timeout_s) {}

  RemotePrepare prepare(const std::string& id, const std::string& authorization) override {
    RemotePrepare out;
    // One client per call: httplib's Client is not meant for concurrent use,
    // and an upload is rare next to the preparation it waits for.
    httplib::Client client(balancer_.host, balancer_.port);
    client.set_connection_timeout(2, 0);
    const auto sec = static_cast<time_t>(std::floor(timeout_s_));
    client.set_read_timeout(sec,
                            static_cast<time_t>((timeout_s_ - static_cast<double>(sec)) * 1e6));
    client.set_write_timeout(5, 0);
    httplib::Headers headers;
    if (!authorization.empty()) headers.emplace("Authorization", authorization);
    auto res =
        client.Post("/v1/meshes/" + id + "/prepare", headers, std::string(), "application/json");
    if (!res) {
      out.detail = "no response from the balancer: " + httplib::to_string(res.error());
      return out;
    }
    out.status = res->status;
    out.body = nlohmann::json::parse(res->body, nullptr, /*allow_exceptions=*/false);
    const bool is_error_doc = out.body.is_object() && out.body.contains("error") &&
                              out.body["error"].is_object() &&
                              out.body["error"].value("code", "").size() > 0;
    const bool is_prepared_doc =
        out.body.is_object() && out.body.value("id", "") == id && out.body.contains("bytes_held") &&
        out.body["bytes_held"].is_number_unsigned() && out.body.contains("prepare_ms") &&
        out.body["prepare_ms"].is_number() &&
        (!out.body.contains("replica") || out.body["replica"].is_null() ||
         out.body["replica"].is_string());
    if (res->status == 200 && is_prepared_doc) {
      out.outcome = RemotePrepare::Outcome::kPrepared;
    } else if ((res->status == 413 || res->status == 422) && is_error_doc) {
      out.outcome = RemotePrepare::Outcome::kRefused;
    } else {
      out.detail = "the balancer answered " + std::to_string(res->status);
      if (is_error_doc) out.detail += " " + out.body["error"].value("code", "");
    }
    return out;
  }

 private:
  HttpEndpoint balancer_;
  double timeout_s_;
};

}  // namespace

std::unique_ptr<Placement> makeBalancerPlacement(const HttpEndpoint& balancer, double timeout_s) {
  return std::make_unique<BalancerPlacement>(balancer, timeout_s);
}

int runServer(const Config& config) {
  // Signals go through a self-pipe to one waiting thread. (Blocking them with
  // pthread_sigmask is not enough: libraries such as OpenBLAS start threads
  // before main, and those would take the default action.)
  if (::pipe2(g_signal_pipe, O_CLOEXEC) != 0) throw std::runtime_error("pipe2 failed");
  struct sigaction sa {};
  sa.sa_handler = onSignal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGTERM, &sa, nullptr);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGHUP, &sa, nullptr);
  signal(SIGPIPE, SIG_IGN);

  Service service(config);
  if (!config.balancer_url.empty()) {
    const auto endpoint = parseHttpUrl(config.balancer_url);
    if (!endpoint) throw std::invalid_argument("bad --balancer-url " + config.balancer_url);
    service.setPlacement(makeBalancerPlacement(*endpoint, config.balancer_timeout_s));
  }
  if (!config.tls_cert.empty()) {
    Server<httplib::SSLServer> svr(config.tls_cert.c_str(), config.tls_key.c_str());
    if (!svr.is_valid()) {
      spdlog::critical("cannot load the TLS certificate {} or key {}", config.tls_cert,
                       config.tls_key);
      return 1;
    }
    return serve(config, service, svr);
  }
  Server<httplib::Server> svr;
  return serve(config, service, svr);
}

namespace {

// Thread pool, timeouts and socket options from the configuration.
template <class Base>
void configureSockets(const Config& config, Server<Base>& svr) {
  const std::size_t pool = config.threads;
  svr.new_task_queue = [pool] { return new httplib::ThreadPool(pool); };
  {
    auto [s, us] = secUsec(config.read_timeout_s);
    svr.set_read_timeout(s, us);
  }
  {
    auto [s, us] = secUsec(config.write_timeout_s);
    svr.set_write_timeout(s, us);
  }
  svr.set_keep_alive_timeout(
      std::max<time_t>(1, static_cast<time_t>(std::ceil(config.keep_alive_timeout_s))));
  svr.set_keep_alive_max_count(config.keep_alive_max);
  // Headers and body go out in separate writes: without TCP_NODELAY, Nagle
  // plus the client's delayed ACK adds ~40 ms to small responses.
  svr.set_tcp_nodelay(true);
  // Declared lengths over the largest limit are refused before reading; the
  // per-route limit is enforced while streaming below.
  svr.set_payload_max_length(
      std::max(config.limits.max_upload_bytes, config.limits.max_query_bytes));

  // Linux: accept() only returns a connection once it has sent data, so
  // clients that connect and stay silent never occupy a worker thread.
  const int defer_s = std::max(1, static_cast<int>(std::ceil(config.read_timeout_s)));
  svr.set_socket_options([defer_s](socket_t sock) {
    httplib::default_socket_options(sock);
    setsockopt(sock, IPPROTO_TCP, TCP_DEFER_ACCEPT, &defer_s, sizeof defer_s);
  });
}

// POST, PUT and PATCH: the body is read here, within the route's limit, and
// only once the caller has been admitted.
void handleStreaming(Service& service, const httplib::Request& req, httplib::Response& res,
                     const httplib::ContentReader& reader) {
  const auto received = Clock::now();
  HttpRequest r = convert(req);
  const std::uint64_t limit = service.bodyLimit(r.method, r.path);
  const bool chunked =
      lowerCopy(req.get_header_value("Transfer-Encoding")).find("chunked") != std::string::npos;
  const bool has_body = chunked || req.get_header_value<std::uint64_t>("Content-Length") > 0;
  if (limit == 0) {
    // No route takes a body here (404, 405): answer without reading it.
    HttpResponse out = service.handle(r, received);
    if (has_body) out.setHeader("Connection", "close");
    return write(std::move(out), res);
  }
  // A key, rate or role refusal (or an upload over the client's
  // concurrent uploads) costs no body: it is never read.
  if (auto refused = service.admit(r, received)) {
    // Small bodies are drained so the connection stays usable (and the
    // client is not reset while still sending); larger ones are not read.
    std::uint64_t drained = 0;
    const bool all_read = !has_body || reader([&](const char*, size_t n) {
      drained += n;
      return drained <= kDrainBytes;
    });
    if (!all_read) refused->setHeader("Connection", "close");
    return write(std::move(*refused), res);
  }
  if (!has_body) {
    // HTTP/1.1: no Content-Length and not chunked means an empty body
    // (httplib 0.11.4 would wait for the peer to close instead).
    return write(service.handle(r, received), res);
  }

  auto refuse = [&](const ApiError& e) {
    HttpResponse out = Service::errorResponse(e);
    out.setHeader("Connection", "close");  // the rest of the body is never read
    service.finish(r, out, matchRoute(r.method, r.path).path_template, received);
    write(std::move(out), res);
  };
  const std::string encoding = lowerCopy(req.get_header_value("Content-Encoding"));
  if (!encoding.empty() && encoding != "identity" && encoding != "gzip" && encoding != "deflate" &&
      encoding != "br") {
    return refuse(ApiError(
        415, codes::kUnsupportedEncoding,
        "Content-Encoding '" + encoding + "' is not supported (identity, gzip, deflate, br)"));
  }
  const std::string length = req.get_header_value("Content-Length");
  if (!length.empty() && encoding.empty()) {
    char* end = nullptr;
    const unsigned long long declared = std::strtoull(length.c_str(), &end, 10);
    if (declared > limit) {
      return refuse(ApiError(413, core::errorCodeName(core::ErrorCode::kTooLarge),
                             "the body of " + length + " bytes exceeds the limit of " +
                                 std::to_string(limit) + " bytes"));
    }
  }
  bool over = false;
  const bool ok = reader([&](const char* data, size_t n) {
    if (r.body.size() + n > limit) {
      over = true;
      return false;
    }
    r.body.append(data, n);
    return true;
  });
  if (over) {
    return refuse(ApiError(
        413, core::errorCodeName(core::ErrorCode::kTooLarge),
        "the body exceeds the limit of " + std::to_string(limit) + " bytes (after decoding)"));
  }
  if (!ok) {
    return refuse(ApiError(400, core::errorCodeName(core::ErrorCode::kInvalidInput),
                           "the request body could not be read (truncated, timed out or "
                           "badly encoded)"));
  }
  write(service.handle(r, received), res);
}

// Every method and path goes to the Service; httplib's own errors and
// escaped exceptions get our error bodies.
template <class Base>
void installHandlers(Service& service, Server<Base>& svr) {
  auto plain = [&service](const httplib::Request& req, httplib::Response& res) {
    const auto received = Clock::now();
    HttpRequest r = convert(req);
    r.body = req.body;
    write(service.handle(r, received), res);
  };

  auto streaming = [&service](const httplib::Request& req, httplib::Response& res,
                              const httplib::ContentReader& reader) {
    handleStreaming(service, req, res, reader);
  };

  const std::string any = ".*";
  svr.Get(any, plain);
  svr.Delete(any, plain);
  svr.Options(any, plain);
  svr.Post(any, streaming);
  svr.Put(any, streaming);
  svr.Patch(any, streaming);

  svr.set_error_handler(httplib::Server::HandlerWithResponse(
      [&service](const httplib::Request& req, httplib::Response& res) {
        if (!res.body.empty() || res.has_header("X-Request-Id")) {
          return httplib::Server::HandlerResponse::Unhandled;  // one of ours
        }
        const auto received = Clock::now();
        HttpRequest r = convert(req);
        HttpResponse out = Service::errorResponse(fromLibraryStatus(res.status));
        service.finish(r, out, "unmatched", received);
        write(std::move(out), res);
        return httplib::Server::HandlerResponse::Handled;
      }));
  svr.set_exception_handler(
      [&service](const httplib::Request& req, httplib::Response& res, std::exception_ptr ep) {
        const auto received = Clock::now();
        HttpRequest r = convert(req);
        HttpResponse out = service.exceptionResponse(ep, r);
        service.finish(r, out, matchRoute(r.method, r.path).path_template, received);
        res.headers.clear();
        write(std::move(out), res);
      });
}

template <class Base>
int serve(const Config& config, Service& service, Server<Base>& svr) {
  configureSockets(config, svr);
  installHandlers(service, svr);

  int port = config.port;
  if (port == 0) {
    port = svr.bind_to_any_port(config.host);
    if (port < 0) port = 0;
  } else if (!svr.bind_to_port(config.host, port)) {
    port = 0;
  }
  if (port == 0) {
    spdlog::critical("cannot bind {}:{}", config.host, config.port);
    return 1;
  }

  svr.raiseBacklog(SOMAXCONN);

  std::thread waiter([&] { handleSignals(config, service, svr); });

  service.setReady(true);
  spdlog::info(
      "listening on {}://{}:{} threads={} solve_threads={} query_threads={} prepare_threads={} "
      "cache_mb={} auth={}",
      config.tls_cert.empty() ? "http" : "https", config.host, port, config.threads,
      service.config().solve_threads, service.config().query_threads,
      service.config().prepare_threads, config.cache_mb, service.authEnabled() ? "on" : "off");
  const bool ok = svr.listen_after_bind();
  // listen_after_bind returns once the pool has finished every request.
  const char wake = 0;  // wakes the waiter when listen() ended on its own
  [[maybe_unused]] auto n = ::write(g_signal_pipe[1], &wake, 1);
  waiter.join();
  spdlog::info("stopped");
  return ok ? 0 : 1;
}

}  // namespace
}  // namespace heatgeo::server
