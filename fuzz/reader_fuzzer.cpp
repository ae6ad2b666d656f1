// Fuzzes the deep OpenEXR reader through its public interface (exr_reader.h, exr_inspect.h), as
// `multirig inspect`, `flatten` and `composite` use it: open, list the parts, read every part and
// every view in full and by a block of rows, under a small memory cap. Seeds: fuzz/corpus/reader
// (tiny files made by make_reader_seeds.cpp) plus tests/data, merged in by scripts/fuzz.sh.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>

#include "fuzz_input.h"
#include "multirig/io/exr_inspect.h"
#include "multirig/io/exr_reader.h"

namespace {
using namespace multirig;

// Small enough that a header claiming a huge image is refused quickly, large enough for the
// real files of tests/data (Leaves.exr reads in full in about 12 MiB).
constexpr size_t kMaxMemory = size_t(64) << 20;
// A file with more parts is read for its first ones only (each part costs a full read).
constexpr size_t kMaxParts = 8;

ReadOptions options_for(int part_index, const std::string& view) {
    ReadOptions o;
    o.part_index = part_index;
    o.view = view;
    o.max_memory = kMaxMemory;
    o.require_z_alpha = false;
    o.trust_sorted_state = false;
    return o;
}

// Every query of the reader, the whole part (when `whole`), then a block of rows that sticks out
// of the data window on every side (the reader must give empty pixels there).
void read_part(DeepExrReader& reader, bool whole) {
    (void)reader.display_window();
    (void)reader.channels();
    (void)reader.header();
    (void)reader.is_tiled();
    (void)reader.declared_sorted();
    (void)reader.warnings();
    ReadReport report;
    const Bounds dw = reader.data_window();
    (void)reader.sample_count(dw);
    if (whole) (void)reader.read_all(&report);
    const int mid = dw.y0 + dw.height() / 2;
    (void)reader.read({dw.x0 - 3, mid - 1, dw.x1 + 2, std::min(dw.y1, mid + 2) + 1}, &report);
    (void)report.to_string();
}

void read_everything(const std::string& path) {
    (void)DeepExrReader::is_deep(path);
    size_t parts = kMaxParts;
    fuzz::refuses_or_runs([&] {
        Inspection in = inspect_exr(path, kMaxMemory);
        parts = std::min(in.parts.size(), kMaxParts);
        (void)to_text(in);
        (void)to_json(in).dump();  // `inspect --json`
    });
    for (size_t p = 0; p < parts; ++p)
        fuzz::refuses_or_runs([&] {
            DeepExrReader reader(path, options_for(int(p), ""));
            read_part(reader, true);
        });
    // The default choice (first deep part, Z and A required) and every view by name.
    fuzz::refuses_or_runs([&] {
        DeepExrReader reader(path, [] {
            ReadOptions o;
            o.max_memory = kMaxMemory;
            return o;
        }());
        read_part(reader, false);  // part_index above read it whole
        for (const std::string& view : reader.views())
            fuzz::refuses_or_runs([&] { (void)read_deep_exr(path, options_for(-1, view)); });
    });
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    read_everything(fuzz::write_input("input.exr", data, size));
    return 0;
}
