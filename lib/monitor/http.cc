#include "monitor/http.h"

#include <arpa/inet.h>
#include <httplib.h>
#include <sys/socket.h>

#include <cerrno>
#include <cstring>
#include <memory>

namespace gamatr::monitor {

Status HttpOptions::Validate() const {
  if (threads < 1 || threads > 4096)
    return Status::InvalidArgument("http threads: must be in [1, 4096]");
  if (keep_alive_s < 1)
    return Status::InvalidArgument("http keep_alive_s: must be >= 1");
  if (keep_alive_max_requests < 1)
    return Status::InvalidArgument(
        "http keep_alive_max_requests: must be >= 1");
  return Status::Ok();
}

namespace {

// 405 with Allow: GET, HEAD for every method but GET and HEAD.
void RouteNotAllowed(httplib::Server* server) {
  const auto not_allowed = [](const httplib::Request&, httplib::Response& res) {
    res.status = 405;
    res.set_header("Allow", "GET, HEAD");
    res.set_content("only GET and HEAD\n", "text/plain; charset=utf-8");
  };
  server->Post(".*", not_allowed);
  server->Put(".*", not_allowed);
  server->Patch(".*", not_allowed);
  server->Delete(".*", not_allowed);
  server->Options(".*", not_allowed);
}

// A server with the options' threads and keep-alive, GET routed to the
// handler, other methods refused; its socket option callback records the
// listening socket in *listen_fd and a setsockopt failure's errno.
std::unique_ptr<httplib::Server> MakeServer(
    const HttpOptions& options, HttpServer::Handler handler,
    std::shared_ptr<int> listen_fd, std::shared_ptr<int> sockopt_errno) {
  auto server = std::make_unique<httplib::Server>();
  const int threads = options.threads;
  server->new_task_queue = [threads] {
    return new httplib::ThreadPool(static_cast<size_t>(threads));
  };
  server->set_keep_alive_timeout(options.keep_alive_s);
  server->set_keep_alive_max_count(
      static_cast<size_t>(options.keep_alive_max_requests));
  server->set_payload_max_length(64 * 1024);
  server->set_tcp_nodelay(true);
  // SO_REUSEADDR only: the library's default adds SO_REUSEPORT, which lets
  // a second server bind the same port and take half its connections.
  server->set_socket_options([listen_fd, sockopt_errno](int sock) {
    int yes = 1;
    if (::setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof yes) != 0)
      *sockopt_errno = errno;
    *listen_fd = sock;
  });
  server->set_default_headers({{"Cache-Control", "no-store"}});
  server->Get(".*", [handler = std::move(handler)](const httplib::Request& req,
                                                   httplib::Response& res) {
    HttpResponse r = handler(req.path);
    res.status = r.status;
    res.set_content(std::move(r.body), r.content_type.c_str());
  });
  RouteNotAllowed(server.get());
  return server;
}

}  // namespace

HttpServer::HttpServer() = default;

HttpServer::~HttpServer() { Stop(); }

Status HttpServer::Listen(const std::string& host, int port, Handler handler,
                          const HttpOptions& options) {
  GAMATR_RETURN_IF_ERROR(options.Validate());
  if (server_) return Status::FailedPrecondition("http: already listening");
  in_addr a{};
  if (::inet_pton(AF_INET, host.c_str(), &a) != 1)
    return Status::InvalidArgument("http_host: not an IPv4 address: " + host);
  if (port < 0 || port > 65535)
    return Status::InvalidArgument("http_port: must be in [0, 65535]");
  // The listening socket and setsockopt's errno, filled when it binds.
  auto listen_fd = std::make_shared<int>(-1);
  auto sockopt_errno = std::make_shared<int>(0);
  std::unique_ptr<httplib::Server> server =
      MakeServer(options, std::move(handler), listen_fd, sockopt_errno);
  errno = 0;
  if (port == 0) {
    port_ = server->bind_to_any_port(host);
    if (port_ <= 0) {
      return Status::Unavailable("http_port: cannot bind " + host +
                                 " to any port: " + std::strerror(errno));
    }
  } else {
    if (!server->bind_to_port(host, port)) {
      return Status::Unavailable("http_port: cannot bind " + host + ":" +
                                 std::to_string(port) + ": " +
                                 std::strerror(errno));
    }
    port_ = port;
  }
  // The library listens with a backlog of 5 (CPPHTTPLIB_LISTEN_BACKLOG,
  // fixed when Debian built it): 50 clients connecting at once overflow it
  // and wait out a 1 s SYN retry. listen() again sets the backlog.
  if (*sockopt_errno != 0) {
    return Status::Unavailable("http_port: SO_REUSEADDR: " +
                               std::string(std::strerror(*sockopt_errno)));
  }
  if (*listen_fd >= 0 && ::listen(*listen_fd, SOMAXCONN) != 0) {
    return Status::Unavailable("http_port: listen: " +
                               std::string(std::strerror(errno)));
  }
  server_ = std::move(server);
  httplib::Server* s = server_.get();
  finished_ = false;
  thread_ = std::thread([this, s] {
    s->listen_after_bind();
    finished_ = true;
  });
  // Until the server runs, stop() would be lost (and Stop() would wait
  // forever); the wait is the thread's first few instructions.
  while (!s->is_running() && !finished_) std::this_thread::yield();
  if (finished_) {
    thread_.join();
    server_.reset();
    return Status::Unavailable("http_port: the server on " + host + ":" +
                               std::to_string(port_) + " did not start");
  }
  return Status::Ok();
}

void HttpServer::Stop() {
  if (!server_) return;
  server_->stop();
  if (thread_.joinable()) thread_.join();
  server_.reset();
}

}  // namespace gamatr::monitor
