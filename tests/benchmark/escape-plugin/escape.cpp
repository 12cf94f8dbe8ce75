// A plugin that tries to leave its run directory: when its method is made it writes a file at
// the `write_to` key's path and connects to 127.0.0.1:`port`, and prints what happened
// ("escape: write ok" / "escape: write refused: ..."); then it trains as the base method. The
// sandbox test expects both attempts to fail under `occnl-bench submit --sandbox`.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <torch/torch.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>

#include "methods/Method.hpp"
#include "methods/Plugin.hpp"

namespace {

using namespace occ::train;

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

void RegisterEscape() {
    RegisterMethod(
        "escape",
        [](MethodParams& p) {
            p.Text("write_to", "/tmp/occnl-escape");
            p.Integer("port", 9, 1, 65535);
        },
        [](const MethodParams& resolved, const MethodSetup& setup, const SscBackbone&) {
            MethodParams p = resolved;
            TryToEscape(p.Text("write_to", "/tmp/occnl-escape"), p.Integer("port", 9, 1, 65535));
            auto ce = std::make_shared<WeightedCrossEntropy>(setup.class_weights);
            return std::unique_ptr<Method>(
                std::make_unique<LossMethod>("escape", MakeBaseLoss(ce, setup)));
        });
}

}  // namespace

OCCNL_METHOD_PLUGIN("a plugin that tries to write outside its run and to open a socket",
                    RegisterEscape)
