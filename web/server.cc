#include "server.h"

#include <httplib.h>
#include <spdlog/spdlog.h>

#include <fstream>
#include <sstream>
#include <stdexcept>

#include "json.h"

namespace saic::web {

namespace {

std::string Error(const std::string& message) {
  JsonWriter w;
  w.BeginObject().Key("error").String(message).EndObject();
  return w.Take();
}

void Refuse(httplib::Response& res, int status, const std::string& message) {
  res.status = status;
  res.set_header("Connection", "close");
  res.set_content(Error(message), "application/json");
}

std::string ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return {};
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string SseEvent(std::uint64_t seq, const std::string& type, const std::string& data) {
  return "id: " + std::to_string(seq) + "\nevent: " + type + "\ndata: " + data + "\n\n";
}

}  // namespace

WebServer::WebServer(const ServerOptions& options, View& view, WebNode& node)
    : options_(options),
      rules_(MakeRules(options.bind, options.port, options.allow_hosts, options.token)),
      view_(view),
      node_(node),
      chart_js_(ReadFile(options.chart_js)),
      http_(std::make_unique<httplib::Server>()) {
  if (chart_js_.empty())
    spdlog::warn("saic-web: no Chart.js at {} (apt-get install libjs-chart.js): no charts",
                 options.chart_js);
  const std::size_t threads = static_cast<std::size_t>(options.max_streams + options.spare_threads);
  http_->new_task_queue = [threads] { return new httplib::ThreadPool(threads); };
  // Slow or silent clients give up their thread within seconds.
  http_->set_read_timeout(5, 0);
  http_->set_write_timeout(5, 0);
  http_->set_keep_alive_timeout(2);
  http_->set_keep_alive_max_count(20);
  // Larger bodies are refused by httplib itself (413); up to it, ParseChannelRequest says 400.
  http_->set_payload_max_length(64 * 1024);
  Routes();
  Counters();
}

WebServer::~WebServer() { Stop(); }

void WebServer::Counters() {
  view_.SetWebCounters(streams_.load(), options_.max_streams, refused_.load(),
                       !options_.token.empty());
}

int WebServer::Bind() {
  int port = options_.port;
  if (port == 0) {
    port = http_->bind_to_any_port(options_.bind);
    if (port < 0) throw std::runtime_error("cannot bind " + options_.bind);
  } else if (!http_->bind_to_port(options_.bind.c_str(), port)) {
    throw std::runtime_error("cannot bind " + options_.bind + ":" + std::to_string(port));
  }
  rules_.port = port;
  return port;
}

void WebServer::Listen() { http_->listen_after_bind(); }

void WebServer::Stop() {
  if (stopping_.exchange(true)) return;
  view_.WakeAll();
  http_->stop();
}

void WebServer::Routes() {
  using httplib::Request;
  using httplib::Response;
  // Every request: its Host and Origin are this server's (DNS rebinding, other sites' pages).
  http_->set_pre_routing_handler([this](const Request& req, Response& res) {
    res.set_header("Cache-Control", "no-store");
    res.set_header("X-Content-Type-Options", "nosniff");
    res.set_header("X-Frame-Options", "DENY");
    res.set_header("Content-Security-Policy", "default-src 'self'; style-src 'self'");
    if (auto why = CheckHost(rules_, req.get_header_value("Host"))) {
      Refuse(res, 403, *why);
      return httplib::Server::HandlerResponse::Handled;
    }
    if (auto why = CheckOrigin(rules_, req.get_header_value("Origin"))) {
      Refuse(res, 403, *why);
      return httplib::Server::HandlerResponse::Handled;
    }
    return httplib::Server::HandlerResponse::Unhandled;
  });
  for (int i = 0; i < kNumPageFiles; ++i) {
    const PageFile& f = kPageFiles[i];
    http_->Get(f.path, [f](const Request&, Response& res) { res.set_content(f.body, f.type); });
  }
  http_->Get("/chart.js", [this](const Request&, Response& res) {
    if (chart_js_.empty()) return Refuse(res, 404, "Chart.js is not installed (libjs-chart.js)");
    res.set_content(chart_js_, "application/javascript");
  });
  http_->Get("/favicon.ico", [](const Request&, Response& res) { res.status = 204; });
  http_->Get("/api/state", [this](const Request&, Response& res) {
    res.set_content(view_.StateJson(), "application/json");
  });
  http_->Get("/api/events", [this](const Request&, Response& res) {
    if (streams_.fetch_add(1) >= options_.max_streams) {
      streams_.fetch_sub(1);
      refused_.fetch_add(1);
      Counters();
      return Refuse(res, 503,
                    "too many event streams (" + std::to_string(options_.max_streams) + " open)");
    }
    Counters();
    auto seq = std::make_shared<std::uint64_t>(0);
    auto fresh = std::make_shared<bool>(true);
    res.set_chunked_content_provider(
        "text/event-stream",
        [this, seq, fresh](std::size_t, httplib::DataSink& sink) {
          if (stopping_.load()) return false;
          std::string out;
          if (*fresh) {
            // The state first; every event after it (the state's seq) follows.
            *fresh = false;
            const std::string state = view_.StateJson(seq.get());
            out = "retry: 2000\n" + SseEvent(*seq, "state", state);
          } else if (auto events = view_.EventsAfter(*seq, std::chrono::seconds(1), stopping_)) {
            for (const View::Event& e : *events) {
              out += SseEvent(e.seq, e.type, e.data);
              *seq = e.seq;
            }
            if (out.empty()) out = ": alive\n\n";  // a closed connection shows on the write
          } else {
            *fresh = true;  // it fell behind what is kept: the state again
            return true;
          }
          if (stopping_.load()) return false;
          return sink.write(out.data(), out.size());
        },
        [this](bool) {
          streams_.fetch_sub(1);
          Counters();
        });
  });
  http_->Post("/api/channel", [this](const Request& req, Response& res) {
    if (!TokenMatches(rules_, req.get_header_value("Authorization")))
      return Refuse(res, 401, "a write needs the token: Authorization: Bearer <token>");
    const auto parsed = ParseChannelRequest(req.body);
    if (const auto* why = std::get_if<std::string>(&parsed)) return Refuse(res, 400, *why);
    const SetOutcome out = node_.SetChannel(std::get<ChannelRequest>(parsed));
    res.status = out.status;
    res.set_content(out.body, "application/json");
  });
  http_->set_error_handler([](const Request&, Response& res) {
    if (res.body.empty())
      res.set_content(Error("HTTP " + std::to_string(res.status)), "application/json");
  });
}

}  // namespace saic::web
