#include "grasp/app/pose_store.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

namespace grasp::app {
namespace {

constexpr std::string_view kFormat = "grasp-fw pose";
constexpr int kVersion = 1;
constexpr std::uintmax_t kMaxPoseFileBytes = std::uintmax_t{64} * 1024;

Error io_error(const std::filesystem::path& p, const char* step) {
  return make_error(ErrorCode::kIo, p.string() + ": " + step + ": " + std::strerror(errno));
}

// Writes all of `content` to fd, retrying short writes.
bool write_all(int fd, std::string_view content) {
  std::size_t done = 0;
  while (done < content.size()) {
    const ssize_t n = ::write(fd, content.data() + done, content.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    done += static_cast<std::size_t>(n);
  }
  return true;
}

Error bad(const std::filesystem::path& p, const std::string& why) {
  return make_error(ErrorCode::kInvalidArgument, p.string() + ": " + why);
}

}  // namespace

std::filesystem::path resolve_state_dir(const std::string& configured) {
  if (!configured.empty()) return configured;
  if (const char* env = std::getenv("STATE_DIRECTORY"); env != nullptr && *env != '\0') {
    const std::string_view v(env);
    return std::string(v.substr(0, v.find(':')));
  }
  return std::string(kDefaultStateDir);
}

Status write_file_atomic(const std::filesystem::path& path, std::string_view content) {
  std::filesystem::path tmp = path;
  tmp += ".tmp";
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) return io_error(tmp, "open");
  if (!write_all(fd, content)) {
    const Error e = io_error(tmp, "write");
    ::close(fd);
    ::unlink(tmp.c_str());
    return e;
  }
  if (::fsync(fd) != 0) {
    const Error e = io_error(tmp, "fsync");
    ::close(fd);
    ::unlink(tmp.c_str());
    return e;
  }
  if (::close(fd) != 0) {
    const Error e = io_error(tmp, "close");
    ::unlink(tmp.c_str());
    return e;
  }
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    const Error e = io_error(path, "rename");
    ::unlink(tmp.c_str());
    return e;
  }
  // The rename itself is durable only once the directory is.
  const std::filesystem::path dir = path.has_parent_path() ? path.parent_path() : std::filesystem::path(".");
  const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dfd < 0) return io_error(dir, "open directory");
  const bool synced = ::fsync(dfd) == 0;
  const Error e = synced ? Error{} : io_error(dir, "fsync directory");
  ::close(dfd);
  if (!synced) return e;
  return {};
}

std::string pose_to_json(const control::JointVector& q) {
  nlohmann::json joints = nlohmann::json::object();
  for (std::size_t j = 0; j < control::kNumJoints; ++j) {
    joints[std::string(control::joint_name(static_cast<control::Joint>(j)))] = q[static_cast<int>(j)];
  }
  const nlohmann::json doc = {{"format", kFormat}, {"version", kVersion}, {"joints", joints}};
  return doc.dump(2) + "\n";
}

Status save_pose(const std::filesystem::path& path, const control::JointVector& q) {
  return write_file_atomic(path, pose_to_json(q));
}

Result<control::JointVector> load_pose(const std::filesystem::path& path, const control::ArmModel& arm) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) return make_error(ErrorCode::kNotFound, path.string() + ": no saved pose");
  const auto size = std::filesystem::file_size(path, ec);
  if (ec) return make_error(ErrorCode::kIo, path.string() + ": unreadable: " + ec.message());
  if (size > kMaxPoseFileBytes) return bad(path, "corrupt: " + std::to_string(size) + " bytes, not a pose file");
  std::ifstream in(path);
  if (!in) return make_error(ErrorCode::kIo, path.string() + ": unreadable: " + std::strerror(errno));
  std::stringstream text;
  text << in.rdbuf();
  const auto doc = nlohmann::json::parse(text.str(), nullptr, false);
  if (doc.is_discarded() || !doc.is_object()) return bad(path, "corrupt: not a JSON object");
  const auto format = doc.find("format");
  if (format == doc.end() || !format->is_string() || format->get<std::string>() != kFormat)
    return bad(path, "corrupt: format is not \"" + std::string(kFormat) + "\"");
  const auto version = doc.find("version");
  if (version == doc.end() || !version->is_number_integer() || version->get<int>() != kVersion)
    return bad(path, "unsupported version (this build reads version " + std::to_string(kVersion) + ")");
  const auto joints = doc.find("joints");
  if (joints == doc.end() || !joints->is_object()) return bad(path, "corrupt: no \"joints\" object");
  control::JointVector q = control::JointVector::Zero();
  for (std::size_t j = 0; j < control::kNumJoints; ++j) {
    const auto joint = static_cast<control::Joint>(j);
    const std::string name(control::joint_name(joint));
    const auto v = joints->find(name);
    if (v == joints->end() || !v->is_number()) return bad(path, "corrupt: joints." + name + " missing");
    const double x = v->get<double>();
    const auto& l = arm.limits(joint);
    if (!std::isfinite(x) || x < l.min || x > l.max) {
      char range[96];
      std::snprintf(range, sizeof range, " = %g is outside its limits [%g, %g]", x, l.min, l.max);
      return bad(path, "joints." + name + range + " (was the arm's config changed?)");
    }
    q[static_cast<int>(j)] = x;
  }
  return q;
}

}  // namespace grasp::app
