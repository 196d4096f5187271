#pragma once
// Input files read whole, with their faults named; outputs that never leave half a file
// under the real name nor a temporary file that the next write cannot recognise.
#include <cstddef>
#include <functional>
#include <ostream>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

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

// The lines of one input, read once front to back (so that a pipe works): from a file, opened
// and refused as readInputFile does and read in blocks, its size checked against `max_bytes`
// while it is read (a huge input is refused after at most that much, in bounded memory); or
// from text already in memory. A reader checks its own limits (rows, increasing time) per line.
class InputLines {
 public:
  InputLines(const std::string& path, std::size_t max_bytes);
  explicit InputLines(std::string_view text);  // `text` must outlive this
  ~InputLines();
  InputLines(const InputLines&) = delete;
  InputLines& operator=(const InputLines&) = delete;
  // The next line without its '\n', valid until the next call; false at the end.
  bool next(std::string_view& line);
  // Whether the line next() returned last had no line end (the input was cut off there).
  bool cut() const { return cut_; }
  // Whether what is not yet returned starts with `prefix` (a look ahead: nothing is consumed).
  bool startsWith(std::string_view prefix);
  // Everything not yet returned, at once (within the byte limit).
  std::string rest();

 private:
  bool fill();  // reads one more block; false at the end of the file
  int fd_ = -1;
  std::string path_;
  std::size_t max_bytes_ = 0, read_bytes_ = 0;
  std::string buffer_;    // a file's bytes not yet returned (from start_)
  std::string_view text_;  // the text: buffer_, or the caller's
  std::size_t start_ = 0;
  bool end_ = false, cut_ = false;
};

// Throws InputError "path: ..." unless `path` is a regular file (or a link to one) or a new
// name in an existing folder: a directory, a device node, a FIFO are refused.
void requireOutputPath(const std::string& path);

// Throws InputError unless the outputs of one command name different files: the same path
// after resolving links, '.' and '..', or the same file (inode) when it exists. Each output
// is (the option that names it, its path); an empty path is not given. An input that an
// output would replace (a page written over the log it draws) is refused the same way.
void requireDistinctOutputs(const std::vector<std::pair<std::string, std::string>>& outputs);

// Writes `content` to a temporary file beside `path` (".NAME.coni-tmp.PID"), flushes it to
// disk, and renames it into place; an existing file keeps its permissions. A symbolic link
// (dangling too, as a shell's '>' does) is written through: its target is replaced, the link
// stays. Temporaries left
// beside `path` by a writer that was killed (their PID is not alive) are removed first.
// Throws InputError naming the path; the old file is then untouched.
void writeFileAtomically(const std::string& path, const std::string& content);
// The same, with the content streamed by `produce` (which may throw: nothing is replaced).
void writeFileAtomically(const std::string& path, const std::function<void(std::ostream&)>& produce);

// FNV-1a, 64 bit, of `bytes` as 16 hex digits: the identity of an input file's content (and a
// sweep's spec_hash). Its offset basis is 1469598103934665603, not the standard's
// 14695981039346656037: fixed so that the hashes results files hold stay valid.
std::string fnv1a64Hex(std::string_view bytes);

// The temporary name writeFileAtomically uses for `path` in process `pid`.
std::string temporaryPathFor(const std::string& path, long pid);

}  // namespace coni
