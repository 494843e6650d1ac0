// A small HTTP/1.0 server for the monitor's views, polled from the
// monitor's loop (no threads): GET only, one response per connection.
// Thread safety: one thread.
#ifndef GAMATR_MONITOR_HTTP_H_
#define GAMATR_MONITOR_HTTP_H_

#include <functional>
#include <string>

#include "common/status.h"

namespace gamatr::monitor {

struct HttpResponse {
  int status = 200;
  std::string content_type = "text/plain; charset=utf-8";
  std::string body;
};

class HttpServer {
 public:
  using Handler = std::function<HttpResponse(const std::string& path)>;
  HttpServer() = default;
  // Owns the listening socket: not copyable.
  HttpServer(const HttpServer&) = delete;
  HttpServer& operator=(const HttpServer&) = delete;
  ~HttpServer();
  // Listens on host:port (port 0: any free port; see port()).
  Status Listen(const std::string& host, int port, Handler handler);
  // Serves the connections that are waiting, for at most timeout_s.
  void Poll(double timeout_s);
  int port() const { return port_; }

 private:
  int fd_ = -1;
  int port_ = 0;
  Handler handler_;
};

}  // namespace gamatr::monitor

#endif  // GAMATR_MONITOR_HTTP_H_
