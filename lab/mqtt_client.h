#pragma once
/// What the lab's telemetry and its watcher share of a libmosquitto client: the broker's address
/// checked, the client made with the user name, password and TLS of docs/lab.md.

#include <string>

struct mosquitto;

namespace tvac::lab {

struct BrokerAddress {
  std::string host, user, text;  ///< text: the address as messages print it (redacted)
  int port = 1883;
  bool tls = false;
};

/// mqtt://[user@]host[:1883] or mqtts://[user@]host[:8883]; InputError naming `where` if not.
BrokerAddress parseBroker(const std::string& url, const std::string& where);

/// A new client (libmosquitto initialised once per process) with the address's user name,
/// `password` (may be empty) and, for mqtts://, TLS against `ca_file`. `client_id` empty: a
/// random one. Throws InputError naming the broker; nothing is left allocated on a throw.
mosquitto* newClient(const BrokerAddress& a, const std::string& client_id, bool clean_session,
                     const std::string& password, const std::string& ca_file, void* self);

}  // namespace tvac::lab
