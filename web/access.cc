#include "access.h"

#include <algorithm>
#include <cctype>

namespace saic::web {
namespace {

std::string Lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

// "name:port" or "[v6]:port" or "name" (port 80) -> name and port; nullopt when malformed.
std::optional<std::pair<std::string, int>> SplitHostPort(std::string_view h) {
  std::string_view name = h, port;
  if (!h.empty() && h.front() == '[') {
    const auto close = h.find(']');
    if (close == std::string_view::npos) return std::nullopt;
    name = h.substr(0, close + 1);
    const std::string_view rest = h.substr(close + 1);
    if (!rest.empty()) {
      if (rest.front() != ':') return std::nullopt;
      port = rest.substr(1);
    }
  } else if (const auto colon = h.rfind(':'); colon != std::string_view::npos) {
    name = h.substr(0, colon);
    port = h.substr(colon + 1);
  }
  if (name.empty()) return std::nullopt;
  int p = 80;
  if (!port.empty() || h.find(':') != std::string_view::npos) {
    if (port.empty() || port.size() > 5) return std::nullopt;
    p = 0;
    for (char c : port) {
      if (c < '0' || c > '9') return std::nullopt;
      p = p * 10 + (c - '0');
    }
  }
  return std::pair{Lower(name), p};
}

bool Allowed(const AccessRules& rules, std::string_view host) {
  const auto hp = SplitHostPort(host);
  if (!hp || hp->second != rules.port) return false;
  return std::find(rules.hosts.begin(), rules.hosts.end(), hp->first) != rules.hosts.end();
}

}  // namespace

bool IsLoopback(std::string_view address) {
  const std::string a = Lower(address);
  return a == "localhost" || a == "::1" || a == "[::1]" || a.rfind("127.", 0) == 0;
}

AccessRules MakeRules(const std::string& bind, int port, const std::vector<std::string>& extra,
                      const std::string& token) {
  AccessRules r;
  r.port = port;
  r.token = token;
  r.hosts = {"127.0.0.1", "localhost", "[::1]"};
  auto add = [&](std::string h) {
    h = Lower(h);
    if (h.find(':') != std::string::npos && h.front() != '[') h = "[" + h + "]";  // IPv6
    if (h != "0.0.0.0" && h != "[::]" &&
        std::find(r.hosts.begin(), r.hosts.end(), h) == r.hosts.end())
      r.hosts.push_back(h);
  };
  add(bind);
  for (const auto& h : extra) add(h);
  return r;
}

std::optional<std::string> CheckHost(const AccessRules& rules, std::string_view host) {
  if (host.empty()) return std::string("no Host header");
  if (!Allowed(rules, host))
    return "Host '" + std::string(host.substr(0, 64)) + "' is not this server's";
  return std::nullopt;
}

std::optional<std::string> CheckOrigin(const AccessRules& rules, std::string_view origin) {
  if (origin.empty()) return std::nullopt;
  const std::string_view scheme = "http://";
  if (origin.substr(0, scheme.size()) != scheme || !Allowed(rules, origin.substr(scheme.size())))
    return "Origin '" + std::string(origin.substr(0, 64)) + "' is not this server's";
  return std::nullopt;
}

bool TokenMatches(const AccessRules& rules, std::string_view authorization) {
  if (rules.token.empty()) return true;
  const std::string_view bearer = "Bearer ";
  if (authorization.substr(0, bearer.size()) != bearer) return false;
  const std::string_view given = authorization.substr(bearer.size());
  // Constant time in the token's length: every byte is compared whatever differs first.
  unsigned diff = given.size() == rules.token.size() ? 0u : 1u;
  for (std::size_t i = 0; i < rules.token.size(); ++i)
    diff |= static_cast<unsigned>(static_cast<unsigned char>(rules.token[i]) ^
                                  static_cast<unsigned char>(i < given.size() ? given[i] : 0));
  return diff == 0;
}

}  // namespace saic::web
