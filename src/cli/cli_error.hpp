#pragma once
// The commands' error line and exit statuses (common/exit_status.hpp).
#include "common/exit_status.hpp"
