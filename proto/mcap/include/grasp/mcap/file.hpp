#pragma once
// The file ends of MCAP (the only I/O in proto/mcap): a Sink writing a new file and a Source
// reading one. Errors name the path and the OS error: "mcap: /rec/a.mcap: write failed at byte
// 1048576: No space left on device".
#include <cstdio>
#include <memory>
#include <string>

#include "grasp/mcap/sink.hpp"
#include "grasp/proto/result.hpp"

namespace grasp::mcap {

class FileSink : public Sink {
 public:
  // Creates (or truncates) `path`.
  static Result<std::unique_ptr<FileSink>> create(const std::string& path);
  ~FileSink() override;
  FileSink(const FileSink&) = delete;
  FileSink& operator=(const FileSink&) = delete;
  Status write(std::span<const std::uint8_t> bytes) override;
  // fflush + fsync: the bytes are on the disk (a full disk shows here at the latest).
  Status flush() override;

 private:
  FileSink(std::FILE* f, std::string path) : f_(f), path_(std::move(path)) {}
  std::FILE* f_;
  std::string path_;
  std::uint64_t written_ = 0;
};

class FileSource : public Source {
 public:
  static Result<std::unique_ptr<FileSource>> open(const std::string& path);
  ~FileSource() override;
  FileSource(const FileSource&) = delete;
  FileSource& operator=(const FileSource&) = delete;
  Result<std::size_t> read(std::span<std::uint8_t> dst) override;

 private:
  FileSource(std::FILE* f, std::string path) : f_(f), path_(std::move(path)) {}
  std::FILE* f_;
  std::string path_;
};

}  // namespace grasp::mcap
