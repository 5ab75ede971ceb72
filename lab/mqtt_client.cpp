#include "lab/mqtt_client.h"

#include <mosquitto.h>

#include <mutex>
#include <stdexcept>

#include "common/input_error.h"
#include "common/url.h"

namespace tvac::lab {

BrokerAddress parseBroker(const std::string& text, const std::string& where) {
  const auto url = parseUrl(text);
  if (!url || (url->scheme != "mqtt" && url->scheme != "mqtts")) {
    throw InputError(
        where, 0, "",
        "'" + redactedUrl(text) +
            "' is not a broker address: use mqtt://host[:port] or mqtts://host[:port]");
  }
  BrokerAddress a;
  a.tls = url->scheme == "mqtts";
  a.host = url->host;
  a.user = url->user;
  a.port = url->port ? url->port : (a.tls ? 8883 : 1883);
  a.text = redactedUrl(text);
  return a;
}

mosquitto* newClient(const BrokerAddress& a, const std::string& client_id, bool clean_session,
                     const std::string& password, const std::string& ca_file, void* self) {
  static std::once_flag init;
  std::call_once(init, [] { mosquitto_lib_init(); });
  mosquitto* m =
      mosquitto_new(client_id.empty() ? nullptr : client_id.c_str(), clean_session, self);
  if (!m) throw std::runtime_error("libmosquitto: cannot create a client");
  auto fail = [&](const std::string& field, const std::string& what) {
    mosquitto_destroy(m);
    throw InputError(a.text, 0, field, what);
  };
  if (!a.user.empty() || !password.empty()) {
    const int rc = mosquitto_username_pw_set(m, a.user.empty() ? nullptr : a.user.c_str(),
                                             password.empty() ? nullptr : password.c_str());
    if (rc != MOSQ_ERR_SUCCESS)
      fail("", std::string("user name and password: ") + mosquitto_strerror(rc));
  }
  if (a.tls) {
    if (ca_file.empty()) fail("ca_file", "an mqtts:// broker needs a CA certificate file (PEM)");
    const int rc = mosquitto_tls_set(m, ca_file.c_str(), nullptr, nullptr, nullptr, nullptr);
    if (rc != MOSQ_ERR_SUCCESS) {
      fail("ca_file", "TLS with CA file " + ca_file + ": " + mosquitto_strerror(rc));
    }
  }
  mosquitto_reconnect_delay_set(m, 1, 30, true);
  return m;
}

}  // namespace tvac::lab
