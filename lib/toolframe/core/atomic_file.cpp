#include "toolframe/core/atomic_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <random>
#include <sstream>

#include "toolframe/core/error.h"

namespace toolframe {
namespace fs = std::filesystem;

void WriteFileAtomic(const fs::path& path, std::string_view contents) {
  const fs::path dir = path.has_parent_path() ? path.parent_path() : fs::path(".");
  std::random_device rd;
  const std::string suffix = ".tmp" + std::to_string(getpid()) + "_" + std::to_string(rd());
  const fs::path tmp = dir / ("." + path.filename().string() + suffix);

  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd < 0) {
    throw InputError(path.string(), "", std::string("cannot create file: ") + std::strerror(errno));
  }
  auto fail = [&](const char* what) {
    const int err = errno;
    ::close(fd);
    ::unlink(tmp.c_str());
    throw InputError(path.string(), "", std::string(what) + ": " + std::strerror(err));
  };
  const char* data = contents.data();
  size_t left = contents.size();
  while (left > 0) {
    const ssize_t n = ::write(fd, data, left);
    if (n < 0) {
      if (errno == EINTR) continue;
      fail("cannot write file");
    }
    data += n;
    left -= static_cast<size_t>(n);
  }
  if (::fsync(fd) != 0) fail("cannot flush file");
  if (::close(fd) != 0) {
    const int err = errno;
    ::unlink(tmp.c_str());
    throw InputError(path.string(), "", std::string("cannot close file: ") + std::strerror(err));
  }
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    const int err = errno;
    ::unlink(tmp.c_str());
    throw InputError(path.string(), "",
                     std::string("cannot rename into place: ") + std::strerror(err));
  }
}

std::string ReadFileLimited(const fs::path& path, std::uintmax_t max_bytes) {
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (ec || !fs::exists(st)) throw InputError(path.string(), "", "file does not exist");
  if (!fs::is_regular_file(st)) throw InputError(path.string(), "", "not a regular file");
  const std::uintmax_t size = fs::file_size(path, ec);
  if (ec) throw InputError(path.string(), "", "cannot read file size: " + ec.message());
  if (size > max_bytes) {
    throw InputError(path.string(), "",
                     "file is " + std::to_string(size) + " bytes, more than the limit of " +
                         std::to_string(max_bytes) + " bytes");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in)
    throw InputError(path.string(), "", std::string("cannot open file: ") + std::strerror(errno));
  std::string data(size, '\0');
  in.read(data.data(), static_cast<std::streamsize>(size));
  if (static_cast<std::uintmax_t>(in.gcount()) != size) {
    throw InputError(path.string(), "", "file changed or could not be read completely");
  }
  return data;
}

}  // namespace toolframe
