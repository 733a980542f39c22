// The plant server: a run's plant (torque sources, or the hydraulic bench) with its measurement model
// and payload schedule, served over a plant link (plant_link.hpp) in lockstep or in real time. Twin of
// nnsmc_pin/realtime/plant_server.py. The plant's side of each period is the simulator's
// (SampledPlant, simulation/sampled_plant.hpp), so a controller in another process reproduces
// simulate(..., mode="sampled", engine="native") exactly.
//
// Per period k the plant sends sensor frame k (sequence k, t = k dt, the measured q and v, the chambers'
// pressures with a hydraulic plant), then holds a command: in lockstep the one answering k (it waits),
// in real time the newest received by k's deadline. A command flagged SAFE holds the safe state for the
// period; a command flagged STOP ends the run. In real time, more than watchdog_periods periods without
// a new command latch the safe state to the end of the run (flagged in every later frame). The last
// frame, flagged END, carries the true state after the last period served. While the plant waits for a
// command it sends its frame again every 50 ms (a controller that connects late, a datagram lost): a
// controller answers each sequence once. The definitions are in plant_server.cpp.
#pragma once

#include "nnsmc/api.hpp"

#include "nnsmc/realtime/plant_link.hpp"
#include "nnsmc/realtime/plant_server_spec.hpp"

namespace nnsmc {

// Serve spec's run over `link` until it ends; `progress` (optional) counts the periods served and
// is how another thread cancels the run (within 50 ms while waiting for a command). Throws
// std::invalid_argument for a spec the server cannot serve (a continuous drive, more joints than a
// frame holds, a brake of the wrong size) before it sends anything.
NNSMC_API PlantServerOutput serve_plant(const PlantServerSpec& spec, PlantEnd& link, BatchProgress* progress = nullptr);

}  // namespace nnsmc
