// saic-web's HTTP side (cpp-httplib): the page, the state, the event stream and the channel
// control (web/README.md has the API).
//   GET  /               the page (web/page/, built into the binary)
//   GET  /chart.js       Chart.js from Debian's libjs-chart.js (--chart-js)
//   GET  /api/state      everything the page shows, as JSON
//   GET  /api/events     Server-Sent Events: "state" first, then every change; at most
//                        --max-streams at once, 503 beyond
//   POST /api/channel    {"bits": C, "erasure": e, "flip": f}: 200 once the channel applied it
//                        (with the step it applies from), 400 bad body, 401 no token, 409
//                        another setter's change took the version, 503 no channel answers
// Every request's Host and Origin must be the server's own (403). The worker threads outnumber
// the streams by `spare_threads`, so that open streams never block a request.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "access.h"
#include "view.h"
#include "web_node.h"

namespace httplib {
class Server;
}

namespace saic::web {

struct ServerOptions {
  std::string bind = "127.0.0.1";
  int port = 8080;  // 0: any free port (Bind says which)
  std::vector<std::string> allow_hosts;
  std::string token;  // empty: none
  int max_streams = 16;
  int spare_threads = 16;
  std::string chart_js = "/usr/share/javascript/chart.js/chart.min.js";
};

class WebServer {
 public:
  WebServer(const ServerOptions& options, View& view, WebNode& node);
  ~WebServer();
  // Binds the address; returns the port (throws std::runtime_error when it cannot).
  int Bind();
  // Serves until Stop().
  void Listen();
  void Stop();

 private:
  void Routes();
  void Counters();
  ServerOptions options_;
  AccessRules rules_;
  View& view_;
  WebNode& node_;
  std::string chart_js_;
  std::unique_ptr<httplib::Server> http_;
  std::atomic<int> streams_{0};
  std::atomic<std::uint64_t> refused_{0};
  std::atomic<bool> stopping_{false};
};

// The page's files, built in (page_assets.cc, generated from web/page/).
struct PageFile {
  const char* path;
  const char* type;
  const char* body;
};
extern const PageFile kPageFiles[];
extern const int kNumPageFiles;

}  // namespace saic::web
