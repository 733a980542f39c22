// Record files: a kernel record (a ControllerStepSpec, a RunSpec) written to disk and read back by
// C++ alone, so that a user's program builds a ControllerStep (or the kernel's plant) from what
// Python exported, without Python (twin of realtime/record_file.py, which exports them).
//
// The format walks the structs' one field list (NNSMC_FIELDS, fields.hpp), so a field added to a
// struct is in its files at once and a file of another build is refused by the field's name. All
// numbers are little-endian; every value starts with a one-byte tag:
//
//   file      = "NNSMCREC" u32:version string:kind value    (kind: the root struct's name)
//   string    = u32:length bytes
//   value     = 'S' string:struct u32:count (string:field value){count}    a struct, fields in order
//             | 'A' string:alternative value        a std::variant, by its alternative's struct name
//             | 'N'                                 std::monostate (the variant's "no value")
//             | 'O' u8:present [value]              std::optional
//             | 'M' u64:rows u64:cols f64{rows*cols}   an Eigen matrix or vector, row by row
//             | 'V' u64:count value{count}          std::vector
//             | 'd' f64 | 'i' i32 | 'l' i64 | 'b' u8 | 'e' i64 (an enum's value)
//             | 'H' string:text u8:generated [string:path string:key]   a model, its first use
//             | 'R' u32:index                       the same model as the index-th 'H' of the file
//
// A model is its Pinocchio text (pin.Model.saveToString(), which RobotModel keeps) and, when it
// evaluates by a generated library (model/generated.hpp), that library's path and structure key.
// Reading loads the library when it is there and carries the key, else the model evaluates by
// Pinocchio's algorithms and the read says so in its notes. Reading checks the magic, the version,
// the kind, every struct's name and its fields (a missing or an extra field is an error naming it,
// with its path in the record) and every tag; it allocates freely (not for a real-time thread).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "nnsmc/api.hpp"
#include "nnsmc/controllers/controller_step_spec.hpp"
#include "nnsmc/simulation/simulator_spec.hpp"

namespace nnsmc {

constexpr char kRecordMagic[] = "NNSMCREC";  // the file's first 8 bytes
constexpr std::uint32_t kRecordVersion = 1;  // raised when the encoding (not a struct) changes

// Write `record` to `path` (through a temporary file renamed over it: whole or not at all).
// std::runtime_error if the file cannot be written.
template <class Record>
NNSMC_API void save_record(const Record& record, const std::string& path);

// Read a `Record` from `path`. std::invalid_argument naming what is wrong (not a record file,
// another version or kind, a missing or extra field with its path, a bad value); std::runtime_error
// if the file cannot be read. `notes`, if given, receives what the read changed without failing: a
// model whose generated library is missing or stale evaluates by Pinocchio's algorithms.
template <class Record>
NNSMC_API Record load_record(const std::string& path, std::vector<std::string>* notes = nullptr);

// The kind of the record in `path` (its root struct's name, e.g. "RunSpec"), from its header.
NNSMC_API std::string record_kind(const std::string& path);

extern template NNSMC_API void save_record<RunSpec>(const RunSpec&, const std::string&);
extern template NNSMC_API RunSpec load_record<RunSpec>(const std::string&, std::vector<std::string>*);
extern template NNSMC_API void save_record<ControllerStepSpec>(const ControllerStepSpec&, const std::string&);
extern template NNSMC_API ControllerStepSpec load_record<ControllerStepSpec>(const std::string&,
                                                                           std::vector<std::string>*);

}  // namespace nnsmc
