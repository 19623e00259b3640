// Packet shapes, shared by host and kernels so both agree on how many pixels
// a work-item covers. A packet of P rays is a PACKET_W x PACKET_H block of
// pixels marched in lockstep with P-wide vector types on CPUs (P = the
// vector unit's float width: 16 with AVX-512, 8 with AVX2, 4 with SSE/NEON);
// P = 1 is one ray per work-item (GPUs). Near-square blocks keep the rays of
// a packet close, so they cross the same bricks.
#ifndef CLOSEUP_PACKET_H
#define CLOSEUP_PACKET_H

#define CU_PACKET_WIDTH(p) ((p) == 16 ? 4 : (p) == 8 ? 4 : (p) == 4 ? 2 : 1)
#define CU_PACKET_HEIGHT(p) ((p) == 16 ? 4 : (p) == 8 ? 2 : (p) == 4 ? 2 : 1)
#define CU_PACKET_VALID(p) ((p) == 1 || (p) == 4 || (p) == 8 || (p) == 16)
// Work-groups are tiles of CU_TILE x CU_TILE pixels (best on PoCL), the unit
// the closeup pass's tile list counts in.
#define CU_TILE 16

#endif
