// The viz plug-in (occnl-viz.so, loaded at first use): programs that draw nothing do not link the
// viz libraries, a drawing command without its plug-in fails before it writes anything, and a
// file that is not the plug-in is refused with the loader's word.
#include <gtest/gtest.h>

#include <algorithm>
#include <regex>
#include <string>

#include "TestUtil.hpp"
#include "ToolRunner.hpp"
#include "occ/viz/Plugin.hpp"

namespace occ::viz {
namespace {

namespace fs = std::filesystem;
using test::RunProgram;
using test::RunTool;

// The shared objects the dynamic loader maps for `program` (ldd's own mechanism).
std::string LoadedObjects(const std::string& program) {
    const test::RunResult r = RunProgram("LD_TRACE_LOADED_OBJECTS=1 " + program, "");
    EXPECT_EQ(r.code, 0) << r.output;
    return r.output;
}

void ExpectNoVizLibraries(const std::string& program) {
    const std::string objects = LoadedObjects(program);
    EXPECT_NE(objects.find("libc.so"), std::string::npos) << "no loader trace: " << objects;
    const std::regex viz("lib(opencv|pcl|vtk|assimp|gdal|gdcm)[^ ]*\\.so");
    std::smatch m;
    EXPECT_FALSE(std::regex_search(objects, m, viz)) << program << " maps " << m.str();
}

TEST(VizPlugin, ProgramsThatDrawNothingLoadNoVizLibrary) {
    ExpectNoVizLibraries(OCCNL_TOOL_PATH);
#ifdef OCCNL_BENCH_PATH
    ExpectNoVizLibraries(OCCNL_BENCH_PATH);
#endif
    // ... while the plug-in does (it is what they load when they draw).
    const std::string module = LoadVizPlugin().string();
    const std::string objects = RunProgram("ldd " + module, "").output;
    EXPECT_NE(objects.find("libopencv_imgcodecs"), std::string::npos) << objects;
    EXPECT_NE(objects.find("libpcl_io"), std::string::npos) << objects;
    EXPECT_NE(objects.find("libassimp"), std::string::npos) << objects;
}

class VizPluginTool : public ::testing::Test {
  protected:
    void SetUp() override {
        const test::RunResult r = RunTool("synth " + (dir_ / "kitti").string() +
                                          " --preset tiny --scans 3 --sequence 00");
        ASSERT_EQ(r.code, 0) << r.output;
    }
    std::string Seq() const { return (dir_ / "kitti/sequences/00").string(); }
    test::TempDir dir_;
};

TEST_F(VizPluginTool, AMissingPluginFailsTheCommandBeforeItWritesAnything) {
    const std::string missing = (dir_ / "nowhere/occnl-viz.so").string();
    const test::RunResult refused =
        RunProgram("OCCNL_VIZ_PLUGIN=" + missing + " " + OCCNL_TOOL_PATH,
                   "voxelize " + Seq() + " " + (dir_ / "vox2").string() + " --save-cloud " +
                       (dir_ / "clouds2").string());
    EXPECT_NE(refused.code, 0) << refused.output;
    EXPECT_NE(refused.output.find("viz plug-in"), std::string::npos) << refused.output;
    EXPECT_NE(refused.output.find(missing), std::string::npos) << refused.output;
    EXPECT_EQ(std::count(refused.output.begin(), refused.output.end(), '\n'), 1) << refused.output;
    EXPECT_FALSE(fs::exists(dir_ / "vox2"));
    EXPECT_FALSE(fs::exists(dir_ / "clouds2"));
    // The same command without clouds needs no plug-in; with the plug-in it writes the clouds.
    const test::RunResult plain = RunProgram("OCCNL_VIZ_PLUGIN=" + missing + " " + OCCNL_TOOL_PATH,
                                             "voxelize " + Seq() + " " + (dir_ / "vox3").string());
    EXPECT_EQ(plain.code, 0) << plain.output;
    EXPECT_TRUE(fs::exists(dir_ / "vox3/voxelize.json"));
    const test::RunResult r = RunTool("voxelize " + Seq() + " " + (dir_ / "vox").string() +
                                      " --save-cloud " + (dir_ / "clouds").string());
    EXPECT_EQ(r.code, 0) << r.output;
    EXPECT_TRUE(fs::exists(dir_ / "clouds/000000.pcd")) << r.output;
}

TEST_F(VizPluginTool, AFileThatIsNotThePluginIsRefused) {
    const fs::path fake = dir_ / "occnl-viz.so";
    test::WriteText(fake, "not a shared object\n");
    const test::RunResult r =
        RunProgram("OCCNL_VIZ_PLUGIN=" + fake.string() + " " + OCCNL_TOOL_PATH,
                   "voxelize " + Seq() + " " + (dir_ / "vox").string() + " --save-cloud " +
                       (dir_ / "clouds").string());
    EXPECT_NE(r.code, 0) << r.output;
    EXPECT_NE(r.output.find(fake.string() + ": cannot load the viz plug-in"), std::string::npos)
        << r.output;
    EXPECT_FALSE(fs::exists(dir_ / "vox"));
    EXPECT_FALSE(fs::exists(dir_ / "clouds"));
}

}  // namespace
}  // namespace occ::viz
