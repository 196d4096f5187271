#include "coni/common/files.hpp"

#include <cerrno>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <streambuf>

#include <dirent.h>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include "coni/common/error.hpp"

namespace coni {
namespace {

namespace fs = std::filesystem;

constexpr const char* kTemporaryTag = ".coni-tmp.";

std::string reason() { return std::strerror(errno); }

std::string megabytes(std::size_t bytes) { return std::to_string(bytes >> 20) + " MiB"; }

// Closes a descriptor on every path out.
struct Descriptor {
  int fd = -1;
  explicit Descriptor(int f) : fd(f) {}
  Descriptor(const Descriptor&) = delete;
  Descriptor& operator=(const Descriptor&) = delete;
  ~Descriptor() {
    if (fd >= 0) ::close(fd);
  }
};

// An ostream buffer over a file descriptor that remembers the first write error.
class DescriptorBuffer final : public std::streambuf {
 public:
  explicit DescriptorBuffer(int fd) : fd_(fd) { setp(buffer_, buffer_ + sizeof buffer_); }
  int error() const { return error_; }
  bool flushAll() { return drain() && error_ == 0; }

 protected:
  int_type overflow(int_type c) override {
    if (!drain()) return traits_type::eof();
    if (!traits_type::eq_int_type(c, traits_type::eof())) {
      *pptr() = traits_type::to_char_type(c);
      pbump(1);
    }
    return traits_type::not_eof(c);
  }
  int sync() override { return drain() ? 0 : -1; }
  std::streamsize xsputn(const char* data, std::streamsize count) override {
    if (count >= static_cast<std::streamsize>(sizeof buffer_)) {  // large blocks go straight out
      if (!drain() || !writeAll(data, static_cast<std::size_t>(count))) return 0;
      return count;
    }
    return std::streambuf::xsputn(data, count);
  }

 private:
  bool drain() {
    const std::size_t pending = static_cast<std::size_t>(pptr() - pbase());
    setp(buffer_, buffer_ + sizeof buffer_);
    return writeAll(buffer_, pending);
  }
  bool writeAll(const char* data, std::size_t count) {
    if (error_ != 0) return false;
    while (count > 0) {
      const ssize_t written = ::write(fd_, data, count);
      if (written < 0) {
        if (errno == EINTR) continue;
        error_ = errno;
        return false;
      }
      data += written;
      count -= static_cast<std::size_t>(written);
    }
    return true;
  }
  int fd_;
  int error_ = 0;
  char buffer_[1 << 16];
};

fs::path folderOf(const fs::path& path) {
  const fs::path parent = path.parent_path();
  return parent.empty() ? fs::path(".") : parent;
}

bool processIsAlive(long pid) {
  if (pid <= 0) return false;
  return ::kill(static_cast<pid_t>(pid), 0) == 0 || errno != ESRCH;  // EPERM: alive, not ours
}

// Removes ".NAME.coni-tmp.PID" beside `target` whose writer is gone (killed mid-write).
void removeStaleTemporaries(const fs::path& target) {
  std::string prefix = ".";  // appended: one chain of + trips a GCC 12 false warning
  prefix += target.filename().string();
  prefix += kTemporaryTag;
  const fs::path folder = folderOf(target);
  DIR* directory = ::opendir(folder.c_str());
  if (!directory) return;
  while (const dirent* entry = ::readdir(directory)) {
    const std::string name = entry->d_name;
    if (name.size() <= prefix.size() || name.compare(0, prefix.size(), prefix) != 0) continue;
    const std::string digits = name.substr(prefix.size());
    if (digits.size() > 10 || digits.find_first_not_of("0123456789") != std::string::npos) continue;
    const long pid = std::stol(digits);
    if (pid != static_cast<long>(::getpid()) && !processIsAlive(pid)) ::unlink((folder / name).c_str());
  }
  ::closedir(directory);
}

// What a link points to, followed to the end of a chain (a relative link from its folder);
// `path` itself when it is no link. A dangling link gives the name it would create.
fs::path followLinks(const fs::path& path) {
  fs::path current = path;
  for (int hops = 0; hops < 40; ++hops) {  // as the kernel's ELOOP limit
    struct stat link_status {};
    if (::lstat(current.c_str(), &link_status) != 0 || !S_ISLNK(link_status.st_mode)) return current;
    std::error_code error;
    const fs::path to = fs::read_symlink(current, error);
    if (error) return current;
    const fs::path parent = current.parent_path();
    current = to.is_absolute() || parent.empty() ? to : parent / to;
  }
  throw InputError(path.string() + ": too many levels of symbolic links");
}

// What the writer renames over: the file itself, or the file a symbolic link points to, also
// a dangling link's target (so that the link survives and is written through, as '>' does).
fs::path resolveTarget(const std::string& path) {
  requireOutputPath(path);
  return followLinks(fs::path(path));
}

void syncFolder(const fs::path& folder) {
  const Descriptor descriptor(::open(folder.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC));
  if (descriptor.fd >= 0) ::fsync(descriptor.fd);  // best effort: the rename is already done
}

}  // namespace

std::string temporaryPathFor(const std::string& path, long pid) {
  const fs::path target(path);
  std::string name = ".";
  name += target.filename().string();
  name += kTemporaryTag;
  name += std::to_string(pid);
  return (folderOf(target) / name).string();
}

namespace {

// Opens an input and refuses what is no file to read: a directory, a device (/dev/zero would
// be read until memory runs out). A FIFO (a pipe given as /dev/stdin) is allowed; it is
// opened without blocking, so that one with no writer reads as empty instead of hanging.
int openInput(const std::string& path, struct stat& status) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK);
  if (fd < 0) throw InputError(path + (errno == ENOENT ? ": cannot open file" : ": cannot open file (" + reason() + ")"));
  Descriptor descriptor(fd);
  if (::fstat(fd, &status) != 0) throw InputError(path + ": cannot read (" + reason() + ")");
  if (S_ISDIR(status.st_mode)) throw InputError(path + ": is a directory, expected a file");
  if (S_ISCHR(status.st_mode) || S_ISBLK(status.st_mode)) throw InputError(path + ": is a device, expected a file");
  const int flags = ::fcntl(fd, F_GETFL);
  if (flags >= 0) ::fcntl(fd, F_SETFL, flags & ~O_NONBLOCK);
  descriptor.fd = -1;
  return fd;
}

}  // namespace

void requireInputFile(const std::string& path) {
  struct stat status {};
  const Descriptor descriptor(openInput(path, status));
}

std::string readInputFile(const std::string& path, std::size_t max_bytes) {
  struct stat status {};
  const Descriptor descriptor(openInput(path, status));
  const std::string too_large = path + ": larger than the limit of " + megabytes(max_bytes) + " for this kind of file";
  if (S_ISREG(status.st_mode) && static_cast<std::size_t>(status.st_size) > max_bytes) throw InputError(too_large);
  std::string content;
  if (S_ISREG(status.st_mode)) content.reserve(static_cast<std::size_t>(status.st_size));
  char buffer[1 << 16];
  while (true) {
    const ssize_t count = ::read(descriptor.fd, buffer, sizeof buffer);
    if (count == 0) break;
    if (count < 0) {
      if (errno == EINTR) continue;
      throw InputError(path + ": cannot read (" + reason() + ")");
    }
    if (content.size() + static_cast<std::size_t>(count) > max_bytes) throw InputError(too_large);
    content.append(buffer, static_cast<std::size_t>(count));
  }
  return content;
}

void requireOutputPath(const std::string& path) {
  if (path.empty()) throw InputError("output path is empty: expected a file name");
  const fs::path target(path);
  if (!target.has_filename() || target.filename() == "." || target.filename() == "..")
    throw InputError(path + ": names a folder, expected a file name");
  struct stat status {};
  if (::stat(path.c_str(), &status) == 0) {
    if (S_ISREG(status.st_mode)) return;
    if (S_ISDIR(status.st_mode)) throw InputError(path + ": is a directory, expected a file name");
    throw InputError(path + ": is not a regular file (a device, FIFO or socket): refused as an output");
  }
  if (errno != ENOENT) throw InputError(path + ": cannot write (" + reason() + ")");
  // A dangling link is written through: its target's folder must exist.
  const fs::path resolved = followLinks(target);
  const fs::path folder = folderOf(resolved);
  if (::stat(folder.c_str(), &status) != 0 || !S_ISDIR(status.st_mode)) {
    if (resolved != target)
      throw InputError(path + ": a symbolic link to '" + resolved.string() + "', whose folder '" + folder.string() +
                       "' does not exist");
    throw InputError(path + ": folder '" + folder.string() + "' does not exist");
  }
}

void requireDistinctOutputs(const std::vector<std::pair<std::string, std::string>>& outputs) {
  struct Identity {
    fs::path resolved;
    bool exists = false;
    dev_t device = 0;
    ino_t inode = 0;
  };
  std::vector<Identity> identities;
  for (const auto& [option, path] : outputs) {
    Identity id;
    if (!path.empty()) {
      std::error_code error;
      const fs::path followed = followLinks(fs::path(path));
      const fs::path absolute = fs::absolute(followed, error);
      id.resolved = (error ? followed : fs::weakly_canonical(absolute, error)).lexically_normal();
      if (error) id.resolved = absolute.lexically_normal();
      struct stat status {};
      if (::stat(path.c_str(), &status) == 0) id.exists = true, id.device = status.st_dev, id.inode = status.st_ino;
    }
    identities.push_back(id);
  }
  for (std::size_t i = 0; i < outputs.size(); ++i)
    for (std::size_t j = 0; j < i; ++j) {
      if (outputs[i].second.empty() || outputs[j].second.empty()) continue;
      const Identity &a = identities[j], &b = identities[i];
      const bool same_file = a.exists && b.exists && a.device == b.device && a.inode == b.inode;
      if (same_file || a.resolved == b.resolved)
        throw InputError("'" + outputs[j].first + " " + outputs[j].second + "' and '" + outputs[i].first + " " +
                         outputs[i].second + "' name the same file: each output needs a file of its own");
    }
}

std::string fnv1a64Hex(std::string_view bytes) {
  std::uint64_t h = 1469598103934665603ull;
  for (const unsigned char c : bytes) h = (h ^ c) * 1099511628211ull;
  char out[17];
  std::snprintf(out, sizeof out, "%016llx", static_cast<unsigned long long>(h));
  return out;
}

InputLines::InputLines(const std::string& path, std::size_t max_bytes) : path_(path), max_bytes_(max_bytes) {
  struct stat status {};
  fd_ = openInput(path, status);
  if (S_ISREG(status.st_mode) && static_cast<std::size_t>(status.st_size) > max_bytes) {
    ::close(fd_);
    fd_ = -1;
    throw InputError(path + ": larger than the limit of " + megabytes(max_bytes) + " for this kind of file");
  }
}

InputLines::InputLines(std::string_view text) : text_(text), end_(true) {}

InputLines::~InputLines() {
  if (fd_ >= 0) ::close(fd_);
}

bool InputLines::fill() {
  if (end_) return false;
  buffer_.erase(0, start_);  // keep only what is not returned yet: memory stays one line and a block
  start_ = 0;
  char block[1 << 16];
  while (true) {
    const ssize_t count = ::read(fd_, block, sizeof block);
    if (count < 0 && errno == EINTR) continue;
    if (count < 0) throw InputError(path_ + ": cannot read (" + reason() + ")");
    if (count == 0) {
      end_ = true;
      text_ = buffer_;
      return false;
    }
    read_bytes_ += static_cast<std::size_t>(count);
    if (read_bytes_ > max_bytes_)
      throw InputError(path_ + ": larger than the limit of " + megabytes(max_bytes_) + " for this kind of file");
    buffer_.append(block, static_cast<std::size_t>(count));
    text_ = buffer_;
    return true;
  }
}

bool InputLines::startsWith(std::string_view prefix) {
  while (text_.size() - start_ < prefix.size())
    if (!fill()) break;
  return text_.substr(start_, prefix.size()) == prefix;
}

std::string InputLines::rest() {
  while (fill()) {
  }
  std::string all(text_.substr(start_));
  start_ = text_.size();
  return all;
}

bool InputLines::next(std::string_view& line) {
  std::size_t end, from = start_;
  while ((end = text_.find('\n', from)) == std::string_view::npos) {
    const std::size_t scanned = text_.size() - start_;  // a long line is searched once, not once a block
    if (!fill()) break;
    from = start_ + scanned;
  }
  if (start_ >= text_.size()) return false;
  cut_ = end == std::string_view::npos;
  line = text_.substr(start_, (cut_ ? text_.size() : end) - start_);
  start_ = cut_ ? text_.size() : end + 1;
  return true;
}

void writeFileAtomically(const std::string& path, const std::function<void(std::ostream&)>& produce) {
  const fs::path target = resolveTarget(path);
  removeStaleTemporaries(target);
  const std::string temporary = temporaryPathFor(target.string(), static_cast<long>(::getpid()));
  struct stat old_status {};
  const bool replacing = ::stat(target.c_str(), &old_status) == 0;

  int fd = ::open(temporary.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
  if (fd < 0 && errno == EEXIST) {  // left by an earlier process that had our PID
    ::unlink(temporary.c_str());
    fd = ::open(temporary.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
  }
  if (fd < 0) throw InputError(path + ": cannot write (" + reason() + ")");
  Descriptor descriptor(fd);
  auto fail = [&](const std::string& what) {
    ::unlink(temporary.c_str());
    throw InputError(path + ": " + what);
  };
  try {
    DescriptorBuffer buffer(fd);
    std::ostream out(&buffer);
    produce(out);
    out.flush();
    if (!buffer.flushAll()) {
      errno = buffer.error();
      fail("write failed (" + reason() + ")");
    }
  } catch (...) {
    ::unlink(temporary.c_str());
    throw;
  }
  if (replacing) ::fchmod(fd, old_status.st_mode & 07777);
  if (::fsync(fd) != 0 && errno != EINVAL) fail("write failed (" + reason() + ")");
  if (::close(descriptor.fd) != 0) {
    descriptor.fd = -1;
    fail("write failed (" + reason() + ")");
  }
  descriptor.fd = -1;
  if (::rename(temporary.c_str(), target.c_str()) != 0) fail("cannot rename into place (" + reason() + ")");
  syncFolder(folderOf(target));
}

void writeFileAtomically(const std::string& path, const std::string& content) {
  writeFileAtomically(path, [&content](std::ostream& out) { out.write(content.data(), static_cast<std::streamsize>(content.size())); });
}

}  // namespace coni
