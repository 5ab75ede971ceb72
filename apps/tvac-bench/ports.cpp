// tvac-bench ports: the machine's serial ports, through libserialport.

#include <cstdio>
#include <iostream>

#include "apps/tvac-bench/shared.h"
#include "drivers/transport/serialport_transport.h"

namespace tvac::apps {

Command portsCommand() {
  return {{"ports"},
          "list the machine's serial ports",
          "Lists this machine's serial ports through libserialport: name, description, and USB\n"
          "vendor:product where known. Simulated instruments live on pseudo-terminals, which\n"
          "are not listed (tvac-sim prints their paths).",
          [](Options&) {},
          [](const Options&) {
            const auto ports = drivers::listSerialPorts();
            if (!ports) {
              std::cerr << "error: " << ports.error().message << "\n";
              return cli::kExitFailure;
            }
            if (ports->empty()) {
              std::cout << "no serial ports found\n";
              return cli::kExitOk;
            }
            std::printf("%-20s %-10s %-10s %s\n", "port", "transport", "VID:PID", "description");
            for (const auto& p : *ports) {
              char vidpid[16] = "-";
              if (p.usb_vid >= 0)
                std::snprintf(vidpid, sizeof vidpid, "%04x:%04x", p.usb_vid, p.usb_pid);
              const std::string serial =
                  p.usb_serial.empty() ? "" : " (serial " + p.usb_serial + ")";
              std::printf("%-20s %-10s %-10s %s%s\n", p.name.c_str(), p.transport.c_str(), vidpid,
                          p.description.c_str(), serial.c_str());
            }
            return cli::kExitOk;
          }};
}

}  // namespace tvac::apps
