// The whole-process counterpart of `multirig flatten`: OpenEXR's own CompositeDeepScanLine
// reads and composites deep scanline passes and the result is written as a flat EXR (R, G, B, A
// half, Z float, ZIP: the layout multirig flatten writes), so that the two can be timed side by
// side as processes (what a farm task costs).
//
//   build/bench/cdsl_flatten_bench OUT.exr IN.exr [IN.exr ...] [--threads=N]
//
// CompositeDeepScanLine 3.1 needs every input to share one data window (bench/flatten_bench.cpp
// writes padded copies of the Weta passes for that). Threads: OpenEXR's global pool (N, 0 = the
// process's CPU allowance), which decodes the inputs' lines and compresses the output.
#include <Imath/half.h>
#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfCompositeDeepScanLine.h>
#include <OpenEXR/ImfDeepScanLineInputFile.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfOutputFile.h>
#include <OpenEXR/ImfThreading.h>

#include <cstdlib>
#include <cstring>
#include <exception>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "multirig/base/threads.h"

int main(int argc, char** argv) {
    int threads = 0;
    std::vector<std::string> files;
    for (int i = 1; i < argc; ++i) {
        if (std::strncmp(argv[i], "--threads=", 10) == 0)
            threads = std::atoi(argv[i] + 10);
        else
            files.push_back(argv[i]);
    }
    if (files.size() < 2) {
        std::cerr << "usage: cdsl_flatten_bench OUT.exr IN.exr [IN.exr ...] [--threads=N]\n";
        return 2;
    }
    try {
        Imf::setGlobalThreadCount(multirig::resolve_threads(threads));
        std::vector<std::unique_ptr<Imf::DeepScanLineInputFile>> inputs;
        Imf::CompositeDeepScanLine comp;
        for (size_t k = 1; k < files.size(); ++k) {
            inputs.push_back(std::make_unique<Imf::DeepScanLineInputFile>(files[k].c_str()));
            comp.addSource(inputs.back().get());
        }
        const Imath::Box2i dw = comp.dataWindow();
        const size_t w = size_t(dw.max.x - dw.min.x + 1), h = size_t(dw.max.y - dw.min.y + 1);
        const char* names[] = {"R", "G", "B", "A", "Z"};
        std::vector<std::vector<float>> planes(5, std::vector<float>(w * h));
        const ptrdiff_t origin = ptrdiff_t(dw.min.x) + ptrdiff_t(dw.min.y) * ptrdiff_t(w);
        Imf::FrameBuffer in;
        for (int c = 0; c < 5; ++c)
            in.insert(
                names[c],
                Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(planes[size_t(c)].data() - origin),
                           sizeof(float), sizeof(float) * w));
        comp.setFrameBuffer(in);
        comp.readPixels(dw.min.y, dw.max.y);

        // OpenEXR 3.1 does not narrow float to half when writing: colour is converted here.
        std::vector<std::vector<Imath::half>> halves(4);
        Imf::Header header(inputs[0]->header().displayWindow(), dw);
        header.compression() = Imf::ZIP_COMPRESSION;
        Imf::FrameBuffer out;
        for (int c = 0; c < 4; ++c) {
            halves[size_t(c)].assign(planes[size_t(c)].begin(), planes[size_t(c)].end());
            header.channels().insert(names[c], Imf::Channel(Imf::HALF));
            out.insert(
                names[c],
                Imf::Slice(Imf::HALF, reinterpret_cast<char*>(halves[size_t(c)].data() - origin),
                           sizeof(Imath::half), sizeof(Imath::half) * w));
        }
        header.channels().insert("Z", Imf::Channel(Imf::FLOAT));
        out.insert("Z", Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(planes[4].data() - origin),
                                   sizeof(float), sizeof(float) * w));
        Imf::OutputFile file(files[0].c_str(), header);
        file.setFrameBuffer(out);
        file.writePixels(int(h));
    } catch (const std::exception& e) {
        std::cerr << "cdsl_flatten_bench: " << e.what() << "\n";
        return 2;
    }
    return 0;
}
