#pragma once

// The rules every OccNL command follows for what it writes (docs/formats.md, "Outputs"):
// inputs are read-only, a directory output appears all at once or not at all, and an existing
// directory is only replaced when it holds earlier output of the same command and --force says so.
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "occ/core/Error.hpp"

namespace occ::io {

namespace fs = std::filesystem;

/// The one pattern of OccNL's temporary names: "<final name>.occnl-tmp.<host>.<pid>", beside the
/// final path (so that the last rename stays on one file system). Every temporary file and staging
/// directory of every command is named by this function.
fs::path TempPathFor(const fs::path& final_path);
/// "<host>.<pid>": this process, as TempPathFor's names end (also names per-process records such
/// as a pack build's journal).
std::string ProcessTag();

/// The owner of an OccNL temporary name: host and process id, or nullopt when `filename` does not
/// follow TempPathFor's pattern.
struct TempOwner {
    std::string host;
    long pid = 0;
    std::string final_name;  // the name the temporary stood for
    bool Running() const;    // false only when it is of this host and the process is gone
};
std::optional<TempOwner> ParseTempName(const std::string& filename);

/// Removes the OccNL temporaries in `dir` whose process no longer runs; with `final_name`, only
/// those that stood for that name. Nothing else is ever removed. Returns how many were removed.
int RemoveStaleTemps(const fs::path& dir, const std::string& final_name = {},
                     bool recursive = false);

/// The path with links and "." / ".." resolved as far as it exists (absolute).
fs::path ResolvedPath(const fs::path& p);
/// Whether `dir` is a directory with no entry (false when it cannot be read).
bool IsEmptyDirectory(const fs::path& dir);

/// Throws occ::Error("OUT: is the input DIR ..." / "is inside the input" / "contains the input")
/// when an output path and an input path overlap (after resolving links and "..").
void CheckOutsideInputs(const fs::path& out, const std::vector<fs::path>& inputs);

/// The checks before a command writes a single file (a PNG, a mesh, scores.json): not inside an
/// input, and, when it exists, replaced only with `force` (a file cannot say which command wrote
/// it). The file itself is then written with io::WriteAtomic.
void CheckFileOutput(const fs::path& file, const std::vector<fs::path>& inputs, bool force);

/// What a command writes into an output directory: its name for messages, its record (written
/// last; its presence is what says the directory is this command's complete output) and the
/// extensions of the NNNNNN<ext> frame files it writes.
struct OutputKind {
    std::string command;                   // "occnl voxelize"
    std::string record;                    // "voxelize.json"
    std::vector<std::string> frame_exts;   // {".bin", ".label", ".invalid", ".occluded"}
    std::vector<std::string> other_files;  // further names it writes ({} for most)
};

/// The output kinds of the `occnl` commands.
const OutputKind& VoxelizeOutput();
const OutputKind& RefineOutput();
const OutputKind& NoiseOutput();
const OutputKind& ExportOutput();
const OutputKind& CloudOutput();
const OutputKind& SynthOutput();  // a sequence directory; its record is truth/scenario.yaml
/// The kind of voxel directory whose record is in `dir`, or nullptr.
const OutputKind* RecordedKind(const fs::path& dir);

/// The checks before a command writes OUT: not an input (CheckOutsideInputs); absent or empty;
/// or holding earlier output of the same command (its record, and only names the command writes)
/// and `force`. Throws occ::Error with the reason otherwise. Returns true when OUT holds earlier
/// output that will be replaced.
bool CheckOutput(const fs::path& out, const OutputKind& kind, const std::vector<fs::path>& inputs,
                 bool force);

/// A directory output made all at once: everything is written under Dir() (a staging directory
/// beside OUT, named by TempPathFor), the record last; Commit() then puts it in OUT's place in one
/// rename (or an atomic exchange with the earlier output under --force). Destroyed without Commit
/// (an error, an exception), it removes the staging directory: OUT is then as before.
class StagedOutput {
  public:
    StagedOutput(const fs::path& out, const OutputKind& kind, const std::vector<fs::path>& inputs,
                 bool force);
    ~StagedOutput();
    StagedOutput(const StagedOutput&) = delete;
    StagedOutput& operator=(const StagedOutput&) = delete;

    const fs::path& Dir() const { return stage_; }
    const fs::path& Final() const { return out_; }
    /// Flushes the staged files to disk, then makes them OUT. Throws when the record is missing.
    void Commit();
    /// `message` with the staging directory named as OUT (full paths and the short forms), so
    /// that errors name what the user gave.
    std::string Public(const std::string& message) const;
    /// Runs write(Dir()) then Commit(); an occ::Error of either is rethrown naming OUT.
    template <typename Write>
    void Produce(Write&& write) {
        try {
            write(stage_);
            Commit();
        } catch (const Error& e) {
            throw Error(Public(e.what()));
        }
    }

  private:
    void RemoveEarlier(const fs::path& earlier) const;
    fs::path out_, stage_;
    OutputKind kind_;
    bool committed_ = false;
};

}  // namespace occ::io
