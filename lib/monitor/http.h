// The monitor's HTTP server, on cpp-httplib: HTTP/1.1 with keep-alive,
// GET and HEAD on every path the handler serves, 404 for the paths it does
// not, 405 (with Allow: GET, HEAD) for the other methods. Requests are
// served on a pool of threads, several clients at once (a Prometheus
// scraper beside open dashboards).
// Thread safety: Listen, Stop and the destructor from one thread; the
// handler is called concurrently from the pool's threads and must be
// thread-safe itself.
#ifndef GAMATR_MONITOR_HTTP_H_
#define GAMATR_MONITOR_HTTP_H_

#include <atomic>
#include <functional>
#include <memory>
#include <string>
#include <thread>

#include "common/status.h"

namespace httplib {
class Server;
}

namespace gamatr::monitor {

struct HttpResponse {
  int status = 200;
  std::string content_type = "text/plain; charset=utf-8";
  std::string body;
};

struct HttpOptions {
  // Threads serving connections; a keep-alive connection holds one while
  // it is open, so this bounds the clients served at once.
  int threads = 64;
  // An idle keep-alive connection is closed after this long.
  int keep_alive_s = 5;
  // Requests served on one connection before it is closed.
  int keep_alive_max_requests = 1000;
  Status Validate() const;
};

class HttpServer {
 public:
  // Called with the request's path (no query string). status 404 for a
  // path it does not serve.
  using Handler = std::function<HttpResponse(const std::string& path)>;
  HttpServer();
  HttpServer(const HttpServer&) = delete;
  HttpServer& operator=(const HttpServer&) = delete;
  ~HttpServer();  // Stop()
  // Binds host:port (port 0: any free port; see port()) and starts serving.
  Status Listen(const std::string& host, int port, Handler handler,
                const HttpOptions& options = HttpOptions());
  // Stops accepting, closes the connections and joins the threads.
  void Stop();
  int port() const { return port_; }

 private:
  std::unique_ptr<httplib::Server> server_;
  std::thread thread_;
  std::atomic<bool> finished_{false};  // listen_after_bind returned
  int port_ = 0;
};

}  // namespace gamatr::monitor

#endif  // GAMATR_MONITOR_HTTP_H_
