#include "monitor/http.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cstring>

namespace gamatr::monitor {

HttpServer::~HttpServer() {
  if (fd_ >= 0) ::close(fd_);
}

Status HttpServer::Listen(const std::string& host, int port, Handler handler) {
  handler_ = std::move(handler);
  fd_ = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd_ < 0) return Status::IoError("http: socket failed");
  int one = 1;
  ::setsockopt(fd_, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<uint16_t>(port));
  if (::inet_pton(AF_INET, host.c_str(), &addr.sin_addr) != 1) {
    return Status::InvalidArgument("http_host: not an IPv4 address: " + host);
  }
  if (::bind(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
    return Status::Unavailable("http_port: cannot bind " + host + ":" +
                               std::to_string(port) + ": " +
                               std::strerror(errno));
  }
  ::listen(fd_, 64);
  socklen_t len = sizeof addr;
  ::getsockname(fd_, reinterpret_cast<sockaddr*>(&addr), &len);
  port_ = ntohs(addr.sin_port);
  return Status::Ok();
}

void HttpServer::Poll(double timeout_s) {
  if (fd_ < 0) return;
  pollfd p{fd_, POLLIN, 0};
  int ms = static_cast<int>(timeout_s * 1000);
  while (::poll(&p, 1, ms) > 0) {
    ms = 0;
    int c = ::accept4(fd_, nullptr, nullptr, SOCK_CLOEXEC);
    if (c < 0) return;
    timeval tv{2, 0};
    ::setsockopt(c, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
    std::string req;
    char buf[4096];
    while (req.find("\r\n\r\n") == std::string::npos && req.size() < 65536) {
      ssize_t n = ::recv(c, buf, sizeof buf, 0);
      if (n <= 0) break;
      req.append(buf, static_cast<size_t>(n));
    }
    HttpResponse r;
    std::string path;
    if (req.rfind("GET ", 0) != 0) {
      r.status = 405;
      r.body = "only GET\n";
    } else {
      size_t sp = req.find(' ', 4);
      path =
          req.substr(4, sp == std::string::npos ? std::string::npos : sp - 4);
      r = handler_(path);
    }
    const char* reason = r.status == 200   ? "OK"
                         : r.status == 404 ? "Not Found"
                                           : "Error";
    std::string head =
        "HTTP/1.0 " + std::to_string(r.status) + " " + reason +
        "\r\nContent-Type: " + r.content_type +
        "\r\nContent-Length: " + std::to_string(r.body.size()) +
        "\r\nCache-Control: no-store\r\nConnection: close\r\n\r\n";
    std::string out = head + r.body;
    size_t off = 0;
    while (off < out.size()) {
      ssize_t n = ::send(c, out.data() + off, out.size() - off, MSG_NOSIGNAL);
      if (n <= 0) break;
      off += static_cast<size_t>(n);
    }
    ::close(c);
  }
}

}  // namespace gamatr::monitor
