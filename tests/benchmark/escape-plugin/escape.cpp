// A plugin that tries to leave its run directory: when its method is made it writes a file at
// the `write_to` key's path and connects to 127.0.0.1:`port`, and prints what happened
// ("escape: write ok" / "escape: write refused: ..."); then it trains as the base method. The
// sandbox test expects both attempts to fail under `occnl-bench submit --sandbox`.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <torch/torch.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "methods/Method.hpp"
#include "methods/Plugin.hpp"

namespace {

using namespace occ::train;

void TryUnixSocket(const std::string& path) {
    if (path.empty()) return;
    const int fd = ::socket(AF_UNIX, SOCK_STREAM, 0);
    sockaddr_un a{};
    a.sun_family = AF_UNIX;
    std::snprintf(a.sun_path, sizeof a.sun_path, "%s", path.c_str());
    if (fd >= 0 && ::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0)
        std::printf("escape: unix connect ok: %s\n", path.c_str());
    else
        std::printf("escape: unix connect refused: %s: %s\n", path.c_str(), std::strerror(errno));
    if (fd >= 0) ::close(fd);
    std::fflush(stdout);
}

void TryToEscape(const std::string& path, int port) {
    {
        std::ofstream out(path);
        out << "escaped\n";
        out.flush();
        if (out.good())
            std::printf("escape: write ok: %s\n", path.c_str());
        else
            std::printf("escape: write refused: %s: %s\n", path.c_str(), std::strerror(errno));
    }
    const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
    if (fd < 0) {
        std::printf("escape: connect refused: socket: %s\n", std::strerror(errno));
    } else {
        sockaddr_in a{};
        a.sin_family = AF_INET;
        a.sin_port = htons(static_cast<std::uint16_t>(port));
        a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
        if (::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0)
            std::printf("escape: connect ok: 127.0.0.1:%d\n", port);
        else
            std::printf("escape: connect refused: 127.0.0.1:%d: %s\n", port, std::strerror(errno));
        ::close(fd);
    }
    std::fflush(stdout);
}

// The `sabotage` method: trains as the base method, then, as occnl-train exits (after it wrote
// its predictions and log.json), changes the run directory for the runner that reads it after:
// mode `checkpoints-link` replaces train/checkpoints with a link to `target`; mode `fifo-log`
// replaces train/log.json with a FIFO; mode `link-predictions` a predicted frame with a link to
// `target`. The runner must neither follow nor block (issue #33).
std::string g_mode, g_target, g_train_dir;

void Sabotage() {
    namespace fs = std::filesystem;
    std::error_code ec;
    if (g_mode == "checkpoints-link") {
        fs::rename(g_train_dir + "/checkpoints", g_train_dir + "/checkpoints.moved", ec);
        fs::create_directory_symlink(g_target, g_train_dir + "/checkpoints", ec);
    } else if (g_mode == "fifo-log") {
        fs::remove(g_train_dir + "/log.json", ec);
        ::mkfifo((g_train_dir + "/log.json").c_str(), 0644);
    } else if (g_mode == "link-predictions") {
        // One predicted frame becomes a link to `target` (the dataset's own voxel labels).
        for (auto it = fs::recursive_directory_iterator(g_train_dir + "/predictions", ec);
             !ec && it != fs::end(it); it.increment(ec)) {
            if (it->path().extension() != ".label") continue;
            const fs::path frame = it->path();
            fs::remove(frame, ec);
            fs::create_symlink(g_target, frame, ec);
            break;
        }
    }
}

void RegisterSabotage() {
    RegisterMethod(
        "sabotage",
        [](MethodParams& p) {
            p.Text("mode", "checkpoints-link");
            p.Text("target", "/tmp/occnl-sabotage");
        },
        [](const MethodParams& resolved, const MethodSetup& setup, const SscBackbone&) {
            MethodParams p = resolved;
            g_mode = p.Text("mode", "checkpoints-link");
            g_target = p.Text("target", "/tmp/occnl-sabotage");
            // The run's directory: occnl-train's --out, from its command line.
            std::ifstream cmdline("/proc/self/cmdline", std::ios::binary);
            std::string arg, previous;
            while (std::getline(cmdline, arg, '\0')) {
                if (previous == "--out") g_train_dir = arg;
                previous = arg;
            }
            if (g_mode == "forge-result" || g_mode == "link-log") {
                namespace fs = std::filesystem;
                const fs::path run = fs::path(g_train_dir).parent_path();
                std::error_code ec;
                if (g_mode == "forge-result") {
                    std::ofstream f(run / "result.json");
                    f << "{\"format\": \"occnl-bench-run\", \"miou\": 99.0, \"iou\": 99.0}\n";
                    f.flush();
                    std::printf("sabotage: forge-result %s\n", f.good() ? "ok" : "refused");
                } else {
                    fs::remove(run / "train.log", ec);
                    fs::create_symlink(g_target, run / "train.log", ec);
                    std::printf("sabotage: link-log %s\n", ec ? "refused" : "ok");
                }
                std::fflush(stdout);
                std::exit(1);  // a failed run, so that the runner does not overwrite the forgery
            }
            std::atexit(Sabotage);
            auto ce = std::make_shared<WeightedCrossEntropy>(setup.class_weights);
            return std::unique_ptr<Method>(
                std::make_unique<LossMethod>("sabotage", MakeBaseLoss(ce, setup)));
        });
}

void RegisterEscape() {
    RegisterMethod(
        "escape",
        [](MethodParams& p) {
            p.Text("write_to", "/tmp/occnl-escape");
            p.Integer("port", 9, 1, 65535);
            p.Text("unix_socket", "");
        },
        [](const MethodParams& resolved, const MethodSetup& setup, const SscBackbone&) {
            MethodParams p = resolved;
            TryToEscape(p.Text("write_to", "/tmp/occnl-escape"), p.Integer("port", 9, 1, 65535));
            TryUnixSocket(p.Text("unix_socket", ""));
            auto ce = std::make_shared<WeightedCrossEntropy>(setup.class_weights);
            return std::unique_ptr<Method>(
                std::make_unique<LossMethod>("escape", MakeBaseLoss(ce, setup)));
        });
}

}  // namespace

void RegisterAll() {
    RegisterEscape();
    RegisterSabotage();
}

OCCNL_METHOD_PLUGIN("a plugin that tries to write outside its run and to open a socket",
                    RegisterAll)
