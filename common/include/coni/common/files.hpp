#pragma once
// Input files read whole, with their faults named; outputs that never leave half a file
// under the real name nor a temporary file that the next write cannot recognise.
#include <cstddef>
#include <functional>
#include <ostream>
#include <string>

namespace coni {

// Budgets of the readers: larger inputs are refused with the limit named, never read until
// memory runs out (a YAML config, spec or scene; a reference file or flight log).
inline constexpr std::size_t kMaxYamlBytes = std::size_t{16} << 20;
inline constexpr std::size_t kMaxCsvBytes = std::size_t{1} << 30;

// Throws InputError "path: ..." unless `path` can be opened for reading and is a file (a
// directory or a device is refused; a pipe is allowed).
void requireInputFile(const std::string& path);
// The whole content of `path`, refused as requireInputFile does or when over `max_bytes`.
std::string readInputFile(const std::string& path, std::size_t max_bytes);

// Throws InputError "path: ..." unless `path` is a regular file (or a link to one) or a new
// name in an existing folder: a directory, a device node, a FIFO are refused.
void requireOutputPath(const std::string& path);

// Writes `content` to a temporary file beside `path` (".NAME.coni-tmp.PID"), flushes it to
// disk, and renames it into place; an existing file keeps its permissions. Temporaries left
// beside `path` by a writer that was killed (their PID is not alive) are removed first.
// Throws InputError naming the path; the old file is then untouched.
void writeFileAtomically(const std::string& path, const std::string& content);
// The same, with the content streamed by `produce` (which may throw: nothing is replaced).
void writeFileAtomically(const std::string& path, const std::function<void(std::ostream&)>& produce);

// The temporary name writeFileAtomically uses for `path` in process `pid`.
std::string temporaryPathFor(const std::string& path, long pid);

}  // namespace coni
