// unitree_transport.h — the Transport over the Unitree SDK2 (DDS topics rt/lowstate, rt/lowcmd).
// Compiled only with -DHDC_WITH_UNITREE_SDK2=ON (needs the vendor SDK installed).
#pragma once

#include <memory>
#include <string>

#include "transport.h"

namespace hdc::h1 {

class UnitreeTransport final : public Transport {
 public:
  // Initialises DDS on the network interface (e.g. "eth0") and opens both topics. With
  // release_mode, first asks the robot's motion service to release control (as the SDK
  // examples do before low-level control). Throws hdc::Error on failure.
  explicit UnitreeTransport(const std::string& network_interface, bool release_mode = true);
  ~UnitreeTransport() override;

  bool receive(LowState& state, double& stamp) override;
  bool send(const LowCmd& cmd) override;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace hdc::h1
