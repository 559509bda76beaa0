// Who may talk to saic-web: the Host and Origin of every request must be
// the server's own (a page of another site, or a name rebound to 127.0.0.1 by DNS, is refused),
// and a write must carry the token when the server has one (--token-file; required when it is
// bound to anything but loopback). Pure functions over the request's headers.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace saic::web {

struct AccessRules {
  int port = 0;
  // The host names (no port) a request may name in Host and Origin: 127.0.0.1, localhost,
  // [::1], the bound address and every --allow-host.
  std::vector<std::string> hosts;
  std::string token;  // empty: writes need none (loopback only)
};

// 127.0.0.0/8, ::1 and localhost: the addresses saic-web binds without a token.
bool IsLoopback(std::string_view address);

// The rules for a server bound to `bind`:`port` (with `extra` host names allowed).
AccessRules MakeRules(const std::string& bind, int port, const std::vector<std::string>& extra,
                      const std::string& token);

// nullopt when allowed, else why not (the message of the 403).
std::optional<std::string> CheckHost(const AccessRules& rules, std::string_view host);
// An empty Origin (not sent: curl, scripts) passes; else it must be http://<allowed host>.
std::optional<std::string> CheckOrigin(const AccessRules& rules, std::string_view origin);
// The Authorization header carries "Bearer <token>" (compared in constant time); true when the
// server has no token.
bool TokenMatches(const AccessRules& rules, std::string_view authorization);

}  // namespace saic::web
