#include <pcl/io/pcd_io.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <unistd.h>

#include "occ/core/Error.hpp"
#include "occ/io/OutputDir.hpp"
#include "viz/Backend.hpp"

namespace occ::viz::backend {

void WriteLabelledPcd(const std::filesystem::path& path,
                      const std::vector<fusion::FusedPoint>& points) {
    pcl::PointCloud<pcl::PointXYZL> cloud;
    cloud.resize(points.size());
    for (std::size_t n = 0; n < points.size(); ++n) {
        pcl::PointXYZL& p = cloud[n];
        p.x = points[n].x;
        p.y = points[n].y;
        p.z = points[n].z;
        p.label = points[n].label;
    }
    cloud.width = static_cast<std::uint32_t>(points.size());
    cloud.height = 1;
    cloud.is_dense = true;
    const std::string tmp = io::TempPathFor(path).string();
    pcl::PCDWriter writer;
    if (writer.writeBinary(tmp, cloud) != 0) {
        std::filesystem::remove(tmp);
        Fail(path.string(), ": cannot write PCD");
    }
    std::error_code ec;
    std::filesystem::rename(tmp, path, ec);
    if (ec) Fail(path.string(), ": cannot rename temporary file (", ec.message(), ")");
}

std::vector<fusion::FusedPoint> ReadLabelledPcd(const std::filesystem::path& path) {
    pcl::PointCloud<pcl::PointXYZL> cloud;
    if (pcl::io::loadPCDFile(path.string(), cloud) != 0) Fail(path.string(), ": cannot read PCD");
    std::vector<fusion::FusedPoint> points(cloud.size());
    for (std::size_t n = 0; n < cloud.size(); ++n)
        points[n] = {cloud[n].x, cloud[n].y, cloud[n].z, cloud[n].label};
    return points;
}

}  // namespace occ::viz::backend
