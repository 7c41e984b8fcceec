#pragma once
/// The exit status of every qsc command (listed in the README).

namespace qsc::runtime::exit_code {

inline constexpr int kOk = 0;             // realizable / certified / no violation
inline constexpr int kNotSatisfied = 10;  // unrealizable / certificate failed / violation found
inline constexpr int kUndecided = 11;     // the certificate could not decide (neither ok nor failed)
inline constexpr int kUsage = 64;
inline constexpr int kInvalidInput = 65;  // invalid spec, table or config (message names the JSON path)
inline constexpr int kUnreadable = 66;
inline constexpr int kInternal = 70;
inline constexpr int kCannotWrite = 73;
inline constexpr int kTimedOut = 124;     // --timeout reached (as coreutils' timeout)
inline constexpr int kInterrupted = 130;  // SIGINT (128 + 2)
inline constexpr int kTerminated = 143;   // SIGTERM (128 + 15)

}  // namespace qsc::runtime::exit_code
