#include "hdc/input_file.h"

#include <algorithm>
#include <cerrno>
#include <cstring>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include "hdc/error.h"

namespace hdc {

namespace {

const char* file_kind(mode_t mode) {
  if (S_ISDIR(mode)) return "a directory";
  if (S_ISFIFO(mode)) return "a FIFO";
  if (S_ISCHR(mode)) return "a character device";
  if (S_ISBLK(mode)) return "a block device";
  if (S_ISSOCK(mode)) return "a socket";
  return "not a regular file";
}

// Closes the descriptor on every path out.
struct Fd {
  int fd;
  ~Fd() {
    if (fd >= 0) ::close(fd);
  }
};

// Opens and checks `path` (see input_file.h), then reads at most `limit` bytes of it.
std::string read_checked(const std::string& path, const std::string& what, std::uint64_t max_bytes,
                         std::uint64_t limit, std::uint64_t* size_out) {
  if (path.find('\0') != std::string::npos) throw Error(Status::IO, what + " path contains a NUL byte");
  Fd f{::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC)};
  if (f.fd < 0) throw Error(Status::IO, path + ": cannot open " + what + ": " + std::strerror(errno));
  struct stat st {};
  if (::fstat(f.fd, &st) != 0) throw Error(Status::IO, path + ": cannot stat " + what + ": " + std::strerror(errno));
  if (!S_ISREG(st.st_mode))
    throw Error(Status::IO, path + ": " + what + " is " + file_kind(st.st_mode) + ", not a regular file");
  const auto size = static_cast<std::uint64_t>(st.st_size);
  if (size > max_bytes)
    throw Error(Status::IO, path + ": " + what + " is " + std::to_string(size) + " bytes, more than the limit of " +
                                std::to_string(max_bytes));
  if (size_out) *size_out = size;
  std::string out(static_cast<std::size_t>(std::min(size, limit)), '\0');
  std::size_t got = 0;
  while (got < out.size()) {
    const ssize_t n = ::read(f.fd, out.data() + got, out.size() - got);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) throw Error(Status::IO, path + ": reading " + what + " failed: " + std::strerror(errno));
    if (n == 0) break;  // the file shrank while we read: keep what is there
    got += static_cast<std::size_t>(n);
  }
  out.resize(got);
  return out;
}

}  // namespace

std::string read_input_file(const std::string& path, const std::string& what, std::uint64_t max_bytes) {
  return read_checked(path, what, max_bytes, max_bytes, nullptr);
}

std::uint64_t check_input_file(const std::string& path, const std::string& what, std::uint64_t max_bytes) {
  std::uint64_t size = 0;
  (void)read_checked(path, what, max_bytes, 0, &size);
  return size;
}

std::string read_input_file_head(const std::string& path, const std::string& what, std::uint64_t max_bytes,
                                 std::uint64_t head_bytes) {
  return read_checked(path, what, max_bytes, head_bytes, nullptr);
}

}  // namespace hdc
