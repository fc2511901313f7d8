// The error type lives in the core layer (core/error.h); this name stays for code above the API layer
// that still includes it (tests/test_failure_paths.cpp).
#pragma once
#include "core/error.h"
