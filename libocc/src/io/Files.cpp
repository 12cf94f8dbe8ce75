#include "occ/io/Files.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <functional>

#include "occ/core/Error.hpp"
#include "occ/io/OutputDir.hpp"

static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__,
              "SemanticKITTI files are little-endian; OccNL reads them without swapping");

namespace occ::io {

namespace {

const char* FileKind(unsigned mode) {
    if (S_ISDIR(mode)) return "a directory";
    if (S_ISFIFO(mode)) return "a FIFO";
    if (S_ISSOCK(mode)) return "a socket";
    if (S_ISCHR(mode) || S_ISBLK(mode)) return "a device";
    return "not a plain file";
}

// Opens `path` for reading and returns its descriptor, its size in `size`. Throws naming the file.
// Only a regular file is read (a link to one is fine): a FIFO would block the reader forever and
// a device such as /dev/zero would never end. O_NONBLOCK makes the open of a FIFO return at once;
// it changes nothing for a regular file.
int OpenRegular(const fs::path& path, std::size_t& size, const std::string& name) {
    const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0) Fail(name, ": cannot open (", std::strerror(errno), ")");
    struct stat st {};
    if (::fstat(fd, &st) != 0) {
        const int err = errno;
        ::close(fd);
        Fail(name, ": cannot stat (", std::strerror(err), ")");
    }
    if (!S_ISREG(st.st_mode)) {
        ::close(fd);
        Fail(name, ": not a regular file (", FileKind(st.st_mode), "; refused)");
    }
    size = static_cast<std::size_t>(st.st_size);
    return fd;
}

int OpenSized(const fs::path& path, std::size_t& size) {
    return OpenRegular(path, size, ShortPath(path));
}

// Reads exactly `n` bytes into `out`; returns how many it read before an error or the end.
std::size_t ReadFull(int fd, void* out, std::size_t n) {
    std::size_t done = 0;
    while (done < n) {
        const ::ssize_t got = ::read(fd, static_cast<char*>(out) + done, n - done);
        if (got < 0 && errno == EINTR) continue;
        if (got <= 0) break;
        done += static_cast<std::size_t>(got);
    }
    return done;
}

}  // namespace

std::vector<std::uint8_t> ReadBytes(const fs::path& path) {
    std::size_t size = 0;
    const int fd = OpenRegular(path, size, path.string());
    std::vector<std::uint8_t> bytes;
    bytes.reserve(size);
    std::uint8_t buffer[1 << 16];
    ::ssize_t n = 0;
    while ((n = ::read(fd, buffer, sizeof buffer)) != 0) {
        if (n < 0 && errno == EINTR) continue;
        if (n < 0) {
            ::close(fd);
            Fail(path.string(), ": read error (", std::strerror(errno), ")");
        }
        bytes.insert(bytes.end(), buffer, buffer + n);
    }
    ::close(fd);
    return bytes;
}

void CheckPathComponent(const std::string& name, const std::string& what) {
    const bool ok = !name.empty() && name.size() <= 64 && name[0] != '.' &&
                    std::all_of(name.begin(), name.end(), [](char c) {
                        return std::isalnum(static_cast<unsigned char>(c)) != 0 || c == '.' ||
                               c == '_' || c == '-' || c == '+';
                    });
    if (!ok) {
        std::string shown;
        for (const char c : name.substr(0, 64))
            shown += std::isprint(static_cast<unsigned char>(c)) != 0 ? std::string(1, c) : "?";
        Fail(what, ": '", shown, "' cannot name a folder (use 1-64 letters, digits, '.', '_', '-' ",
             "or '+', not starting with '.')");
    }
}

std::vector<std::uint8_t> ReadHead(const fs::path& path, std::size_t max_bytes) {
    std::size_t size = 0;
    const int fd = OpenSized(path, size);
    std::vector<std::uint8_t> bytes(std::min(size, max_bytes));
    bytes.resize(ReadFull(fd, bytes.data(), bytes.size()));
    ::close(fd);
    return bytes;
}

void ReadExactInto(const fs::path& path, std::size_t expected, const char* what,
                   std::vector<std::uint8_t>& buffer) {
    ExactReader(path, expected, what).Next(buffer, expected);
}

ExactReader::ExactReader(const fs::path& path, std::size_t expected, const char* what)
    : path_(path) {
    fd_ = OpenSized(path, size_);
    if (size_ != expected) {
        ::close(fd_);
        Fail(ShortPath(path), ": ", size_, " bytes, expected ", expected, " (", what, ")");
    }
}

ExactReader::~ExactReader() { ::close(fd_); }

const std::uint8_t* ExactReader::Next(std::vector<std::uint8_t>& buffer, std::size_t bytes) {
    const std::size_t want = std::min(bytes, size_ - offset_);
    buffer.resize(want);
    const std::size_t done = ReadFull(fd_, buffer.data(), want);
    if (done < want)
        Fail(ShortPath(path_), ": read error after ", offset_ + done, " of ", size_, " bytes");
    offset_ += want;
    return buffer.data();
}

void ReadExactInChunks(const fs::path& path, std::size_t expected, const char* what,
                       std::size_t chunk, std::vector<std::uint8_t>& buffer,
                       const std::function<void(const std::uint8_t* data, std::size_t offset,
                                                std::size_t size)>& consume) {
    if (chunk == 0) Fail("ReadExactInChunks: chunk must be positive");
    ExactReader file(path, expected, what);
    while (file.Offset() < file.Size()) {
        const std::size_t offset = file.Offset();
        const std::uint8_t* data = file.Next(buffer, chunk);
        consume(data, offset, file.Offset() - offset);
    }
}

std::string ReadText(const fs::path& path) {
    const std::vector<std::uint8_t> bytes = ReadBytes(path);
    return {bytes.begin(), bytes.end()};
}

std::string ReadUntrustedText(const fs::path& path, std::size_t max_bytes) {
    const int fd = ::open(path.c_str(), O_RDONLY | O_NOFOLLOW | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0) {
        const int err = errno;
        if (err == ELOOP)
            Fail(ShortPath(path), ": a link, not a regular file (the file was replaced; refused)");
        Fail(ShortPath(path), ": cannot open (", std::strerror(err), ")");
    }
    struct stat st {};
    if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
        ::close(fd);
        Fail(ShortPath(path), ": not a regular file (a FIFO, socket or device; refused)");
    }
    if (static_cast<std::uint64_t>(st.st_size) > max_bytes) {
        ::close(fd);
        Fail(ShortPath(path), ": ", st.st_size, " bytes, more than the ", max_bytes, " allowed");
    }
    std::string text(static_cast<std::size_t>(st.st_size), '\0');
    std::size_t done = 0;
    while (done < text.size()) {
        const ssize_t n = ::read(fd, text.data() + done, text.size() - done);
        if (n <= 0) break;
        done += static_cast<std::size_t>(n);
    }
    ::close(fd);
    text.resize(done);
    return text;
}

void WriteAtomic(const fs::path& path, const void* data, std::size_t size) {
    const fs::path tmp = TempPathFor(path);
    std::FILE* f = std::fopen(tmp.c_str(), "wb");
    if (f == nullptr) Fail(path.string(), ": cannot write (", std::strerror(errno), ")");
    const bool ok = (size == 0 || std::fwrite(data, 1, size, f) == size) && std::fflush(f) == 0;
    if (std::fclose(f) != 0 || !ok) {
        std::remove(tmp.c_str());
        Fail(path.string(), ": write failed (disk full?)");
    }
    std::error_code ec;
    fs::rename(tmp, path, ec);
    if (ec) {
        std::remove(tmp.c_str());
        Fail(path.string(), ": cannot rename temporary file (", ec.message(), ")");
    }
}

void ReadSized(const fs::path& path, std::size_t unit, const char* what,
               const std::function<void*(std::size_t bytes)>& storage) {
    std::size_t size = 0;
    const int fd = OpenSized(path, size);
    if (size % unit != 0) {
        ::close(fd);
        Fail(ShortPath(path), ": size ", size, " bytes is not a multiple of ", unit, " (", what,
             "); the file is truncated or not of this format");
    }
    // Straight into the caller's storage, without a second copy. One byte more than fstat said
    // would mean the file grew while it was read.
    bool ok = false;
    try {
        void* out = size == 0 ? nullptr : storage(size);
        char extra = 0;
        ok = ReadFull(fd, out, size) == size && ::read(fd, &extra, 1) == 0;
    } catch (...) {
        ::close(fd);
        throw;
    }
    ::close(fd);
    if (!ok) Fail(ShortPath(path), ": read error (file changed while reading?)");
}

template <typename T>
std::vector<T> ReadArray(const fs::path& path, std::size_t group, const char* what) {
    std::vector<T> values;
    ReadSized(path, sizeof(T) * group, what, [&](std::size_t bytes) -> void* {
        values.resize(bytes / sizeof(T));
        return values.data();
    });
    return values;
}

template std::vector<float> ReadArray<float>(const fs::path&, std::size_t, const char*);
template std::vector<std::uint32_t> ReadArray<std::uint32_t>(const fs::path&, std::size_t,
                                                             const char*);
template std::vector<std::uint16_t> ReadArray<std::uint16_t>(const fs::path&, std::size_t,
                                                             const char*);
template std::vector<std::uint8_t> ReadArray<std::uint8_t>(const fs::path&, std::size_t,
                                                           const char*);

void MakeDirectories(const fs::path& dir) {
    std::error_code ec;
    fs::create_directories(dir, ec);
    if (ec) Fail(dir.string(), ": cannot create (", ec.message(), ")");
}

std::string ShortPath(const fs::path& path, int parts) {
    std::vector<fs::path> pieces(path.begin(), path.end());
    fs::path out;
    const int n = static_cast<int>(pieces.size());
    for (int i = std::max(0, n - parts); i < n; ++i) out /= pieces[static_cast<std::size_t>(i)];
    return out.string();
}

std::vector<int> ListFrames(const fs::path& dir, const std::string& ext) {
    std::vector<int> frames;
    for (const fs::directory_entry& e : fs::directory_iterator(dir)) {
        if (e.path().extension() != ext) continue;
        const std::string stem = e.path().stem().string();
        const bool numeric = stem.size() == 6 && std::all_of(stem.begin(), stem.end(), [](char c) {
                                 return std::isdigit(static_cast<unsigned char>(c)) != 0;
                             });
        if (!numeric) Fail(ShortPath(e.path()), ": not a six-digit frame name");
        frames.push_back(std::stoi(stem));
    }
    std::sort(frames.begin(), frames.end());
    return frames;
}

std::string FrameName(int index) {
    char name[16];
    std::snprintf(name, sizeof name, "%06d", index);
    return name;
}

}  // namespace occ::io
