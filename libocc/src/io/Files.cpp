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

std::vector<std::uint8_t> ReadBytes(const fs::path& path) {
    std::FILE* f = std::fopen(path.c_str(), "rb");
    if (f == nullptr) Fail(path.string(), ": cannot open (", std::strerror(errno), ")");
    std::vector<std::uint8_t> bytes;
    std::uint8_t buffer[1 << 16];
    std::size_t n = 0;
    while ((n = std::fread(buffer, 1, sizeof buffer, f)) > 0)
        bytes.insert(bytes.end(), buffer, buffer + n);
    const bool failed = std::ferror(f) != 0;
    std::fclose(f);
    if (failed) Fail(path.string(), ": read error");
    return bytes;
}

namespace {

// Opens `path` for reading and returns its descriptor, its size in `size`. Throws naming the file.
int OpenSized(const fs::path& path, std::size_t& size) {
    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) Fail(ShortPath(path), ": cannot open (", std::strerror(errno), ")");
    struct stat st {};
    if (::fstat(fd, &st) != 0) {
        const int err = errno;
        ::close(fd);
        Fail(ShortPath(path), ": cannot stat (", std::strerror(err), ")");
    }
    size = static_cast<std::size_t>(st.st_size);
    return fd;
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
