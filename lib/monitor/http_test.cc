#include "monitor/http.h"

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <httplib.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <string>
#include <thread>
#include <vector>

namespace gamatr::monitor {
namespace {

HttpResponse Serve(const std::string& path) {
  HttpResponse r;
  if (path == "/a") {
    r.body = "alpha\n";
  } else if (path == "/json") {
    r.content_type = "application/json";
    r.body = "{\"x\": 1}";
  } else {
    r.status = 404;
    r.body = "not found\n";
  }
  return r;
}

// A raw connection: what the server sends back, request by request.
class RawClient {
 public:
  explicit RawClient(int port) {
    fd_ = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<uint16_t>(port));
    ::inet_pton(AF_INET, "127.0.0.1", &a.sin_addr);
    connected_ = ::connect(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0;
    timeval tv{5, 0};
    ::setsockopt(fd_, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  }
  ~RawClient() { ::close(fd_); }
  bool connected() const { return connected_; }
  // Sends one request and reads one response with a Content-Length body.
  std::string Request(const std::string& request) {
    ::send(fd_, request.data(), request.size(), MSG_NOSIGNAL);
    std::string got;
    char buf[4096];
    for (;;) {
      const size_t head = got.find("\r\n\r\n");
      if (head != std::string::npos) {
        const size_t cl = got.find("Content-Length: ");
        const size_t len =
            cl == std::string::npos ? 0 : std::stoul(got.substr(cl + 16));
        if (got.size() >= head + 4 + len) return got;
      }
      const ssize_t n = ::recv(fd_, buf, sizeof buf, 0);
      if (n <= 0) return got + "<closed>";
      got.append(buf, static_cast<size_t>(n));
    }
  }

 private:
  int fd_ = -1;
  bool connected_ = false;
};

TEST(HttpTest, OneConnectionServesSeveralRequests) {
  HttpServer server;
  ASSERT_TRUE(server.Listen("127.0.0.1", 0, Serve).ok());
  RawClient c(server.port());
  ASSERT_TRUE(c.connected());
  for (int i = 0; i < 3; ++i) {
    const std::string r =
        c.Request("GET /a HTTP/1.1\r\nHost: localhost\r\n\r\n");
    EXPECT_EQ(r.rfind("HTTP/1.1 200", 0), 0u) << r;
    EXPECT_NE(r.find("\r\n\r\nalpha\n"), std::string::npos) << r;
    EXPECT_EQ(r.find("<closed>"), std::string::npos) << r;
  }
}

TEST(HttpTest, HeadHasTheHeadersOfGetAndNoBody) {
  HttpServer server;
  ASSERT_TRUE(server.Listen("127.0.0.1", 0, Serve).ok());
  httplib::Client c("127.0.0.1", server.port());
  auto get = c.Get("/json");
  ASSERT_TRUE(get);
  auto head = c.Head("/json");
  ASSERT_TRUE(head);
  EXPECT_EQ(head->status, 200);
  EXPECT_TRUE(head->body.empty());
  EXPECT_EQ(head->get_header_value("Content-Type"), "application/json");
  EXPECT_EQ(head->get_header_value("Content-Length"),
            std::to_string(get->body.size()));
  EXPECT_EQ(get->body, "{\"x\": 1}");
}

TEST(HttpTest, UnknownPathsAre404AndOtherMethods405) {
  HttpServer server;
  ASSERT_TRUE(server.Listen("127.0.0.1", 0, Serve).ok());
  httplib::Client c("127.0.0.1", server.port());
  auto missing = c.Get("/nothing");
  ASSERT_TRUE(missing);
  EXPECT_EQ(missing->status, 404);
  const auto expect_405 = [](const httplib::Result& res, const char* what) {
    ASSERT_TRUE(res) << what;
    EXPECT_EQ(res->status, 405) << what;
    EXPECT_EQ(res->get_header_value("Allow"), "GET, HEAD") << what;
  };
  expect_405(c.Post("/a", "x", "text/plain"), "POST");
  expect_405(c.Put("/a", "x", "text/plain"), "PUT");
  expect_405(c.Delete("/a"), "DELETE");
}

TEST(HttpTest, FiftyClientsAtOnceAreAllServed) {
  std::atomic<int> in_flight{0}, most{0}, served{0};
  HttpServer server;
  ASSERT_TRUE(
      server
          .Listen("127.0.0.1", 0,
                  [&](const std::string& path) {
                    const int now = ++in_flight;
                    int m = most.load();
                    while (now > m && !most.compare_exchange_weak(m, now)) {
                    }
                    std::this_thread::sleep_for(std::chrono::milliseconds(2));
                    ++served;
                    --in_flight;
                    return Serve(path);
                  })
          .ok());
  constexpr int kClients = 50, kRequests = 20;
  std::atomic<int> ok{0};
  std::vector<std::thread> clients;
  for (int i = 0; i < kClients; ++i) {
    clients.emplace_back([&] {
      httplib::Client c("127.0.0.1", server.port());
      c.set_keep_alive(true);
      c.set_read_timeout(10, 0);
      for (int k = 0; k < kRequests; ++k) {
        auto r = c.Get("/a");
        if (r && r->status == 200 && r->body == "alpha\n") ++ok;
      }
    });
  }
  for (auto& t : clients) t.join();
  EXPECT_EQ(ok.load(), kClients * kRequests);
  EXPECT_EQ(served.load(), kClients * kRequests);
  EXPECT_GT(most.load(), 1);  // served at once, not one after the other
}

TEST(HttpTest, BadOptionsNameTheField) {
  HttpServer server;
  Status s = server.Listen("localhost:80", 0, Serve);
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find("http_host"), std::string::npos) << s.message();
  HttpOptions o;
  o.threads = 0;
  s = server.Listen("127.0.0.1", 0, Serve, o);
  EXPECT_NE(s.message().find("threads"), std::string::npos) << s.message();
  s = server.Listen("127.0.0.1", 70000, Serve);
  EXPECT_NE(s.message().find("http_port"), std::string::npos) << s.message();
  HttpServer first;
  ASSERT_TRUE(first.Listen("127.0.0.1", 0, Serve).ok());
  s = server.Listen("127.0.0.1", first.port(), Serve);
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find("http_port"), std::string::npos) << s.message();
}

TEST(HttpTest, StopRightAfterListenReturns) {
  for (int i = 0; i < 20; ++i) {
    HttpServer server;
    ASSERT_TRUE(server.Listen("127.0.0.1", 0, Serve).ok());
    server.Stop();
    server.Stop();  // idempotent
  }
}

}  // namespace
}  // namespace gamatr::monitor
