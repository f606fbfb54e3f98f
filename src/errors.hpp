#pragma once
// The error convention of every layer (docs/extending.md, "Errors"):
//   - a numerical outcome (a singular law, a diverging rollout, a failed solver) is a Status
//     (src/status.hpp), returned, never thrown;
//   - bad input from the user is thrown as an InputError, whose message names the field and
//     the rule: ProblemError for what a file says (a problem file, a --set, a certificate, a
//     campaign directory), UsageError for a command's arguments, options and environment;
//   - a file that cannot be read or written is a FileError naming the path and the reason;
//   - an interrupt is Interrupted (src/interrupt.hpp);
//   - anything else thrown is a bug (std::logic_error for a broken precondition).
// The command line turns them into exit codes in one place (cli/main.cpp): InputError 2,
// Interrupted 130, everything else (FileError included) 1; Python raises ValueError for an
// InputError (FileNotFoundError for a MissingFileError). Validators (the schema's rules, *_mismatch) return the text of the rule they
// find broken ("" when kept): they are queries, and the caller throws.

#include <stdexcept>
#include <string>

namespace ftstune {

/// Bad input: the message names the field and the rule it broke. (Not a std::logic_error,
/// which is a bug.)
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Bad input in a file the user gave (a problem file and its --set overrides, a certificate,
/// a campaign directory's manifest): names the file, the key and the rule.
class ProblemError : public InputError {
 public:
  using InputError::InputError;
};

/// A file the user named that does not exist (a problem file, a trajectory CSV): still bad
/// input (exit 2), and Python's FileNotFoundError.
class MissingFileError : public ProblemError {
 public:
  using ProblemError::ProblemError;
};

/// Bad input on the command line: an argument, an option, an environment variable that acts
/// as one (FTSTUNE_SIMD_ISA), or settings that cannot go together.
class UsageError : public InputError {
 public:
  using InputError::InputError;
};

/// A file that cannot be read or written (the path and the system's reason).
class FileError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace ftstune
