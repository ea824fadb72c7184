#version 460
// Exclusive prefix sum of u32 counts, one level of a multi-level scan (the host drives the
// levels). A block is SCAN_WORKGROUP invocations × SCAN_VALUES_PER_INVOCATION consecutive
// values (src/shader_constants.rs: 64 × 16). PASS 0: each
// workgroup scans its block in place (exclusive) and writes the block's total to
// sums[block]. PASS 1: adds sums[block] (scanned by the next level) to every value of the
// block. Each invocation runs over its own 16 values sequentially and the workgroup meets at
// two barriers only: on lavapipe a barrier suspends and resumes the whole workgroup, and a
// tree scan over 256 values (17 barriers) took 5–9 ms for 100,000 values. CPU counterpart:
// counterparts::scan::exclusive_scan_cpu.
#extension GL_GOOGLE_include_directive : require
#include "interface.glsl"
#include "constants.glsl"

layout(local_size_x = SCAN_WORKGROUP, local_size_y = 1, local_size_z = 1) in;

layout(set = 0, binding = 0, std430) buffer Values { uint values[]; };
layout(set = 0, binding = 1, std430) buffer BlockSums { uint sums[]; };

// record_count: number of values.
layout(push_constant) uniform Push { DispatchParams params; };

const uint PER_INVOCATION = SCAN_VALUES_PER_INVOCATION;

// Per invocation: the sum of its values, then the sum of the values before them.
shared uint run_offsets[SCAN_WORKGROUP];

void main() {
    uint local = gl_LocalInvocationID.x;
    uint block = gl_WorkGroupID.x + gl_WorkGroupID.y * gl_NumWorkGroups.x;
    uint first = (block * SCAN_WORKGROUP + local) * PER_INVOCATION;
    uint count = params.record_count;
    if (PASS == 0u) {
        uint total = 0u;
        for (uint k = 0u; k < PER_INVOCATION; k++) {
            uint i = first + k;
            total += i < count ? values[i] : 0u;
        }
        run_offsets[local] = total;
        barrier();
        if (local == 0u) {
            uint acc = 0u;
            for (uint k = 0u; k < SCAN_WORKGROUP; k++) {
                uint own = run_offsets[k];
                run_offsets[k] = acc;
                acc += own;
            }
            sums[block] = acc;
        }
        barrier();
        uint acc = run_offsets[local];
        for (uint k = 0u; k < PER_INVOCATION; k++) {
            uint i = first + k;
            if (i < count) {
                uint own = values[i];
                values[i] = acc;
                acc += own;
            }
        }
    } else {
        uint offset = sums[block];
        for (uint k = 0u; k < PER_INVOCATION; k++) {
            uint i = first + k;
            if (i < count) {
                values[i] += offset;
            }
        }
    }
}
