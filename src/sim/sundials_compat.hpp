// The few places where the SUNDIALS 6 and 7 C APIs differ, for the parts
// kneectl uses. Debian ships 6.4; 7 renamed the context's communicator
// argument, removed `realtype` and replaced the per-package error handler
// (CVodeSetErrHandlerFn) with one on the SUNContext.
// Not real-time relevant: everything here is configuration-time.
#pragma once

#include <sundials/sundials_config.h>
#include <sundials/sundials_context.h>
#include <sundials/sundials_types.h>

#ifndef SUNDIALS_VERSION_MAJOR
#error "sundials_config.h does not define SUNDIALS_VERSION_MAJOR (SUNDIALS < 3?)"
#endif
#if SUNDIALS_VERSION_MAJOR < 6
#error "kneectl's CVODE stepper needs SUNDIALS >= 6 (SUNContext)"
#endif

namespace kneectl::sundials_compat {

inline constexpr int major_version = SUNDIALS_VERSION_MAJOR;

#if SUNDIALS_VERSION_MAJOR >= 7
using real = sunrealtype;
#else
using real = realtype;  // 6.x: sunrealtype exists too, but realtype is what its headers use
#endif

// SUNContext_Create without an MPI communicator.
[[nodiscard]] inline int create_context(SUNContext* ctx) noexcept {
#if SUNDIALS_VERSION_MAJOR >= 7
  return SUNContext_Create(SUN_COMM_NULL, ctx);
#else
  return SUNContext_Create(nullptr, ctx);
#endif
}

// True when errors are routed through the SUNContext (7+) rather than
// through CVodeSetErrHandlerFn (6).
inline constexpr bool context_error_handler = SUNDIALS_VERSION_MAJOR >= 7;

}  // namespace kneectl::sundials_compat
