#version 460
// Exclusive prefix sum of u32 counts, one level of a multi-level scan (host drives the
// levels). PASS 0: each workgroup scans its block of 256 values in place (exclusive) and
// writes the block's total to sums[block]. PASS 1: adds sums[block] (scanned by the next
// level) to every value of the block. CPU counterpart: src/gpu/adaptive.rs (scan_cpu).
#extension GL_GOOGLE_include_directive : require
#include "interface.glsl"

layout(local_size_x = 256, local_size_y = 1, local_size_z = 1) in;

layout(set = 0, binding = 0, std430) buffer Values { uint values[]; };
layout(set = 0, binding = 1, std430) buffer BlockSums { uint sums[]; };

// record_count: number of values.
layout(push_constant) uniform Push { DispatchParams params; };

shared uint partial[256];

void main() {
    uint local = gl_LocalInvocationID.x;
    uint block = gl_WorkGroupID.x + gl_WorkGroupID.y * gl_NumWorkGroups.x;
    uint i = block * 256u + local;
    bool inside = i < params.record_count;
    if (PASS == 0u) {
        uint own = inside ? values[i] : 0u;
        partial[local] = own;
        barrier();
        // Hillis–Steele inclusive scan in shared memory.
        for (uint offset = 1u; offset < 256u; offset *= 2u) {
            uint add = local >= offset ? partial[local - offset] : 0u;
            barrier();
            partial[local] += add;
            barrier();
        }
        if (inside) {
            values[i] = partial[local] - own;
        }
        if (local == 255u) {
            sums[block] = partial[255];
        }
    } else {
        if (inside) {
            values[i] += sums[block];
        }
    }
}
