#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

namespace occ::io {

namespace fs = std::filesystem;

/// The whole file as bytes. Throws occ::Error("PATH: cannot open ...") when it cannot be read.
/// Every reader here takes regular files only (a link to one is fine): "PATH: not a regular file
/// (a FIFO; refused)" instead of blocking on a FIFO or reading a device without end.
std::vector<std::uint8_t> ReadBytes(const fs::path& path);
/// Refuses a name read from a file that becomes one path component (a pack variant's folder, say):
/// 1-64 letters, digits, '.', '_', '-', '+', not starting with '.' (no '/', no "..", no newline).
/// "WHAT: 'NAME' cannot name a folder (...)".
void CheckPathComponent(const std::string& name, const std::string& what);
/// At most the first `max_bytes` of a regular file (a header); "SHORT_PATH: ..." errors.
std::vector<std::uint8_t> ReadHead(const fs::path& path, std::size_t max_bytes);
/// The whole file as text.
std::string ReadText(const fs::path& path);

/// A file that someone else may have tampered with (a run directory a sandboxed plugin could
/// write): opened without following a link and without blocking (O_NOFOLLOW | O_NONBLOCK), it
/// must be a regular file of at most `max_bytes`; anything else is an occ::Error naming it ("not
/// a regular file (a link, FIFO or device)", "N bytes, more than the M allowed"). Never blocks.
std::string ReadUntrustedText(const fs::path& path, std::size_t max_bytes);

/// Reads the whole file into `buffer` (resized to its size, capacity kept for reuse); the size must
/// be exactly `expected` bytes, else throws occ::Error("08/voxels/000010.label: N bytes, expected M
/// (what)"). For hot loops that read many equally sized files.
void ReadExactInto(const fs::path& path, std::size_t expected, const char* what,
                   std::vector<std::uint8_t>& buffer);

/// A file that must be exactly `expected` bytes, read front to back in pieces (for reading two
/// files in step). The constructor opens it and checks its size (the messages of ReadExactInto).
class ExactReader {
  public:
    ExactReader(const fs::path& path, std::size_t expected, const char* what);
    ~ExactReader();
    ExactReader(const ExactReader&) = delete;
    ExactReader& operator=(const ExactReader&) = delete;
    /// The next `bytes` bytes (fewer at the end of the file), read into `buffer` (resized to
    /// them, capacity kept); throws occ::Error naming the file on a read error.
    const std::uint8_t* Next(std::vector<std::uint8_t>& buffer, std::size_t bytes);
    std::size_t Size() const { return size_; }
    std::size_t Offset() const { return offset_; }

  private:
    fs::path path_;
    int fd_ = -1;
    std::size_t size_ = 0;
    std::size_t offset_ = 0;
};

/// The same size check, then the file in pieces of at most `chunk` bytes through `buffer` (resized
/// to one piece, capacity kept): consume(data, offset, size) for each, in order. Streaming keeps
/// the memory a frame touches small: on a virtual machine a page of fresh memory costs more than
/// reading it from the page cache.
void ReadExactInChunks(const fs::path& path, std::size_t expected, const char* what,
                       std::size_t chunk, std::vector<std::uint8_t>& buffer,
                       const std::function<void(const std::uint8_t* data, std::size_t offset,
                                                std::size_t size)>& consume);

/// Writes `size` bytes to `path` atomically: to a temporary name beside it, then rename, so a
/// failure never leaves a half-written file. Parent directories must exist.
void WriteAtomic(const fs::path& path, const void* data, std::size_t size);
inline void WriteAtomic(const fs::path& path, const std::vector<std::uint8_t>& bytes) {
    WriteAtomic(path, bytes.data(), bytes.size());
}
inline void WriteAtomic(const fs::path& path, const std::string& text) {
    WriteAtomic(path, text.data(), text.size());
}

/// Reads a headerless little-endian array of T. Throws occ::Error naming the file when its size is
/// not a multiple of sizeof(T) * `group` (for example 4 floats per velodyne point).
template <typename T>
std::vector<T> ReadArray(const fs::path& path, std::size_t group, const char* what);

/// The same checks, reading into storage(bytes), a buffer of the file's size that the caller
/// provides (for example a matrix's own storage, so that the data is not copied again).
void ReadSized(const fs::path& path, std::size_t unit, const char* what,
               const std::function<void*(std::size_t bytes)>& storage);

/// Creates `dir` and its parents; throws occ::Error("DIR: cannot create (...)") on failure.
void MakeDirectories(const fs::path& dir);

/// "08/velodyne/000012.bin" style: the last `parts` components of `path`, for messages.
std::string ShortPath(const fs::path& path, int parts = 3);

/// The frame numbers of the NNNNNN<ext> files in `dir` (ext with the dot), sorted. Throws
/// occ::Error naming the file when such a file's name is not six digits.
std::vector<int> ListFrames(const fs::path& dir, const std::string& ext);

/// Six-digit zero-padded frame name: 12 -> "000012".
std::string FrameName(int index);

}  // namespace occ::io
