// The record files' unit (realtime/record_file.hpp): save_record and load_record over the writer and
// the reader of record_file/, and their instantiations for the records a file may hold.
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <initializer_list>
#include <iterator>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "nnsmc/realtime/record_file.hpp"
#include "record_file/record_reader.hpp"
#include "record_file/record_writer.hpp"

namespace nnsmc {

namespace {

using records::Reader;
using records::Writer;

// A record whose generated library did not load evaluates every model by Pinocchio's algorithms
// (the kernel checks that a run's or a step's models agree with its dynamics field).
void to_pinocchio(RigidBodyTerms& dynamics, std::initializer_list<ModelHandle> models, Reader& reader,
                  const char* kind) {
  if (!reader.lost_a_library() || dynamics != RigidBodyTerms::GENERATED) return;
  for (const ModelHandle& m : models)  // the reader's own models
    if (m) m->generated = nullptr;
  dynamics = RigidBodyTerms::PINOCCHIO;
  reader.note(std::string(kind) + ".dynamics: PINOCCHIO, as its models now evaluate");
}

void adjust(RunSpec& spec, Reader& reader) {
  to_pinocchio(spec.dynamics, {spec.plant.robot, spec.controller.nominal}, reader, "RunSpec");
}

void adjust(ControllerStepSpec& spec, Reader& reader) {
  to_pinocchio(spec.dynamics, {spec.controller.nominal}, reader, "ControllerStepSpec");
}


std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot open the record file " + path + ": " + std::strerror(errno));
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// The header: magic, version, kind.
std::string read_header(Reader& reader) {
  if (reader.raw(8) != std::string(kRecordMagic, 8)) reader.fail("not a record file of nnsmc-pin (no NNSMCREC at its start)");
  const std::uint32_t version = reader.u32();
  if (version != kRecordVersion)
    reader.fail("a record file of format version " + std::to_string(version) + ", but this build reads version " +
                std::to_string(kRecordVersion) + " (export it again with this build)");
  return reader.text();
}

}  // namespace

template <class Record>
void save_record(const Record& record, const std::string& path) {
  Writer writer;
  writer.bytes.append(kRecordMagic, 8);
  writer.u32(kRecordVersion);
  writer.text(Fields<Record>::name);
  writer.value(record);
  const std::string partial = path + ".partial";
  {
    std::ofstream out(partial, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error("cannot write the record file " + partial + ": " + std::strerror(errno));
    out.write(writer.bytes.data(), static_cast<std::streamsize>(writer.bytes.size()));
    out.close();
    if (!out) {
      std::remove(partial.c_str());
      throw std::runtime_error("cannot write the record file " + partial + " (disk full?)");
    }
  }
  if (std::rename(partial.c_str(), path.c_str()) != 0) {
    const std::string why = std::strerror(errno);
    std::remove(partial.c_str());
    throw std::runtime_error("cannot rename " + partial + " to " + path + ": " + why);
  }
}

template <class Record>
Record load_record(const std::string& path, std::vector<std::string>* notes) {
  Reader reader(read_file(path), path, notes);
  const std::string kind = read_header(reader);
  if (kind != Fields<Record>::name)
    reader.fail("holds a " + kind + ", not a " + Fields<Record>::name);
  Record record{};
  reader.root(record);
  if (!reader.at_end()) reader.fail("has bytes after its " + kind + " (a damaged file?)");
  adjust(record, reader);
  return record;
}

std::string record_kind(const std::string& path) {
  Reader reader(read_file(path), path, nullptr);
  return read_header(reader);
}

template NNSMC_API void save_record<RunSpec>(const RunSpec&, const std::string&);
template NNSMC_API RunSpec load_record<RunSpec>(const std::string&, std::vector<std::string>*);
template NNSMC_API void save_record<ControllerStepSpec>(const ControllerStepSpec&, const std::string&);
template NNSMC_API ControllerStepSpec load_record<ControllerStepSpec>(const std::string&, std::vector<std::string>*);

}  // namespace nnsmc
