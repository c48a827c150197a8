// `teach train --nproc N`: N ranks of this same command on this machine, the way torchrun
// starts them (RANK, WORLD_SIZE, LOCAL_RANK, MASTER_ADDR, MASTER_PORT, and the store hosted
// here, TORCHELASTIC_USE_AGENT_STORE=True, so it outlives any rank). Ctrl-C or SIGTERM here
// reaches every rank; when a rank fails the others stop on their own (they name it), and any
// still running after `timeout` are killed.
#pragma once

#include <chrono>
#include <string>
#include <vector>

namespace teach::train {

// `args`: this command's argv without --nproc. Returns the exit code: 0, or the first failed
// rank's (128 + signal for a killed one).
int launch_ranks(int nproc, const std::vector<std::string>& args, std::chrono::milliseconds timeout);

}  // namespace teach::train
