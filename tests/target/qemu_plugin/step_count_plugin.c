/* QEMU TCG plugin: guest instructions of every control step of the Cortex-M7 image, by class.
 *
 *   qemu-system-arm ... -plugin ./libauv_step_count.so,begin=0x<addr>,end=0x<addr>,out=<file>
 *                       [,soft=0x<lo>-0x<hi>]...[,profile=<file>]
 *
 * begin / end: entry addresses of auv_step_begin / auv_step_end (from nm). Every instruction
 * executed between an entry of begin and the next entry of end is one step's. soft: address
 * ranges of software double-precision helpers (libgcc __aeabi_d*, libm); instructions inside
 * them are counted separately (the float build must execute none in a step).
 *
 * Counting is exact per translation block (inline adds at block entry, classes decided at
 * translation time from the Thumb-2 encoding); <file> gets one line per step. Classes:
 * integer ALU, multiply, divide, load/store, branch; VFP (coprocessor 10/11) register
 * transfers and loads/stores; VFP data processing by operation and precision.
 *
 * profile: also writes "<block address> <instructions executed in steps>" per translation
 * block (step_report.py --profile sums them per function). */
#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "qemu_plugin_api.h"

QEMU_PLUGIN_EXPORT int qemu_plugin_version = QEMU_PLUGIN_VERSION;

enum {
  C_ALU,
  C_MUL,
  C_DIV,
  C_LDST,
  C_BRANCH,
  C_VFP_XFER, /* VLDR/VSTR/VLDM/VSTM/VPUSH/VPOP, VMOV core<->VFP, VMRS/VMSR */
  C_SP_ADD,   /* add, sub, abs, neg, compare, move, convert */
  C_SP_MUL,
  C_SP_FMA, /* fused and chained multiply-accumulate */
  C_SP_DIV,
  C_SP_SQRT,
  C_DP_ADD,
  C_DP_MUL,
  C_DP_FMA,
  C_DP_DIV,
  C_DP_SQRT,
  C_SOFT_DP, /* inside a software double helper (also counted in its own class) */
  C_TOTAL,
  C_COUNT
};

static const char* const kNames[C_COUNT] = {
    "alu",    "mul",     "div",    "ldst",   "branch", "vfp_xfer", "sp_add",  "sp_mul",  "sp_fma",
    "sp_div", "sp_sqrt", "dp_add", "dp_mul", "dp_fma", "dp_div",   "dp_sqrt", "soft_dp", "total"};

static uint64_t g_count[C_COUNT];
static uint64_t g_at_begin[C_COUNT];
static uint64_t g_begin_addr, g_end_addr;
static int g_in_step;
static uint64_t g_steps;
static FILE* g_out;

#define MAX_SOFT 64
static uint64_t g_soft_lo[MAX_SOFT], g_soft_hi[MAX_SOFT];
static int g_soft_n;

/* One translation block's executed instructions (profile=). */
struct tb_profile {
  uint64_t vaddr;
  uint64_t insns;
  uint64_t executed; /* in the steps that ended (auv_step_end) */
  uint64_t pending;  /* since the last auv_step_begin, valid if gen == g_gen */
  uint64_t gen;
  struct tb_profile* next;
};
static struct tb_profile* g_profile;
static FILE* g_profile_out;
static uint64_t g_gen; /* counts auv_step_begin entries */

static void on_profiled_tb(unsigned int vcpu, void* udata) {
  (void)vcpu;
  struct tb_profile* p = udata;
  if (!g_in_step) return;
  if (p->gen != g_gen) {
    p->gen = g_gen;
    p->pending = 0;
  }
  p->pending += p->insns;
}

static int vfp_dp_class(uint16_t hw1, uint16_t hw2) {
  const int dp = (hw2 >> 8) & 1;
  const unsigned opc1 = (hw1 >> 4) & 0xB; /* bits 23, 21, 20 of the ARM encoding */
  const unsigned opc2 = hw1 & 0xF;
  const unsigned opc3 = (hw2 >> 6) & 0x3;
  int c;
  switch (opc1) {
    case 0x0: /* VMLA, VMLS */
    case 0x1: /* VNMLA, VNMLS */
    case 0x9: /* VFNMA, VFNMS */
    case 0xA: /* VFMA, VFMS */
      c = C_SP_FMA;
      break;
    case 0x2: /* VMUL, VNMUL */
      c = C_SP_MUL;
      break;
    case 0x8: /* VDIV */
      c = C_SP_DIV;
      break;
    case 0xB:
      c = (opc2 == 0x1 && opc3 == 0x3) ? C_SP_SQRT : C_SP_ADD;
      break;
    default: /* 0x3: VADD, VSUB */
      c = C_SP_ADD;
      break;
  }
  return dp ? c + (C_DP_ADD - C_SP_ADD) : c;
}

static int classify(const uint8_t* d, size_t size) {
  const uint16_t hw1 = (uint16_t)(d[0] | d[1] << 8);
  if (size == 2) {
    if ((hw1 >> 12) == 0x5 || (hw1 >> 12) == 0x6 || (hw1 >> 12) == 0x7 || (hw1 >> 12) == 0x8 ||
        (hw1 >> 12) == 0x9 || (hw1 >> 11) == 0x09 || (hw1 >> 12) == 0xC || (hw1 & 0xF600) == 0xB400)
      return C_LDST; /* LDR/STR forms, literal loads, LDM/STM, PUSH/POP */
    if ((hw1 >> 12) == 0xD || (hw1 >> 11) == 0x1C || (hw1 & 0xFF00) == 0x4700 ||
        (hw1 & 0xF500) == 0xB100)
      return C_BRANCH; /* B<c>, B, BX/BLX, CBZ/CBNZ */
    if ((hw1 & 0xFFC0) == 0x4340) return C_MUL;
    return C_ALU;
  }
  const uint16_t hw2 = (uint16_t)(d[2] | d[3] << 8);
  if ((hw1 & 0xEC00) == 0xEC00) { /* coprocessor, VFP and Advanced SIMD space */
    const unsigned cp = (hw2 >> 8) & 0xF;
    if ((hw1 & 0xFF00) == 0xFE00 && (cp == 10 || cp == 11)) /* VSEL, VMAXNM, VRINT, VCVTA */
      return ((hw2 >> 8) & 1) ? C_DP_ADD : C_SP_ADD;
    if (cp == 10 || cp == 11) {
      if ((hw1 & 0xEF00) == 0xEE00 && (hw2 & 0x10) == 0) return vfp_dp_class(hw1, hw2);
      return C_VFP_XFER;
    }
    return C_ALU;
  }
  if ((hw1 & 0xFE00) == 0xF800 || (hw1 & 0xFE40) == 0xE800 || (hw1 & 0xFE40) == 0xE840)
    return C_LDST; /* single, multiple, dual/exclusive, table branch counted as a load */
  if ((hw1 & 0xF800) == 0xF000 && (hw2 & 0x8000) != 0) return C_BRANCH; /* B, BL, misc */
  if ((hw1 & 0xFF80) == 0xFB00) return C_MUL;
  if ((hw1 & 0xFFE0) == 0xFB80 || (hw1 & 0xFFE0) == 0xFBA0) {
    /* SDIV (FB9x) / UDIV (FBBx) have op2 = 1111 in hw2[7:4]; the rest are long multiplies */
    return ((hw2 >> 4) & 0xF) == 0xF && ((hw1 & 0x10) != 0) ? C_DIV : C_MUL;
  }
  return C_ALU;
}

static int in_soft(uint64_t a) {
  for (int k = 0; k < g_soft_n; ++k)
    if (a >= g_soft_lo[k] && a < g_soft_hi[k]) return 1;
  return 0;
}

static void on_begin(unsigned int vcpu, void* udata) {
  (void)vcpu;
  (void)udata;
  memcpy(g_at_begin, g_count, sizeof g_count);
  g_in_step = 1;
  ++g_gen;
}

static void on_end(unsigned int vcpu, void* udata) {
  (void)vcpu;
  (void)udata;
  if (!g_in_step) return;
  g_in_step = 0;
  for (struct tb_profile* p = g_profile; p != NULL; p = p->next) {
    if (p->gen == g_gen) p->executed += p->pending;
    p->pending = 0;
  }
  if (g_out == NULL) return;
  fprintf(g_out, "%" PRIu64, g_steps++);
  for (int c = 0; c < C_COUNT; ++c) fprintf(g_out, " %" PRIu64, g_count[c] - g_at_begin[c]);
  fputc('\n', g_out);
  fflush(g_out);
}

static void on_tb(qemu_plugin_id_t id, struct qemu_plugin_tb* tb) {
  (void)id;
  uint64_t n[C_COUNT] = {0};
  const size_t count = qemu_plugin_tb_n_insns(tb);
  for (size_t k = 0; k < count; ++k) {
    struct qemu_plugin_insn* insn = qemu_plugin_tb_get_insn(tb, k);
    const uint64_t a = qemu_plugin_insn_vaddr(insn);
    const size_t size = qemu_plugin_insn_size(insn);
    const uint8_t* d = (const uint8_t*)qemu_plugin_insn_data(insn);
    ++n[classify(d, size)];
    ++n[C_TOTAL];
    if (in_soft(a)) ++n[C_SOFT_DP];
    if (a == g_begin_addr)
      qemu_plugin_register_vcpu_insn_exec_cb(insn, on_begin, QEMU_PLUGIN_CB_NO_REGS, NULL);
    if (a == g_end_addr)
      qemu_plugin_register_vcpu_insn_exec_cb(insn, on_end, QEMU_PLUGIN_CB_NO_REGS, NULL);
  }
  for (int c = 0; c < C_COUNT; ++c) {
    if (n[c] != 0)
      qemu_plugin_register_vcpu_tb_exec_inline(tb, QEMU_PLUGIN_INLINE_ADD_U64, &g_count[c], n[c]);
  }
  if (g_profile_out != NULL && count > 0) {
    struct tb_profile* p = calloc(1, sizeof *p);
    if (p == NULL) return;
    struct qemu_plugin_insn* first = qemu_plugin_tb_get_insn(tb, 0);
    p->vaddr = qemu_plugin_insn_vaddr(first);
    p->insns = n[C_TOTAL];
    p->next = g_profile;
    g_profile = p;
    qemu_plugin_register_vcpu_insn_exec_cb(first, on_profiled_tb, QEMU_PLUGIN_CB_NO_REGS, p);
  }
}

static void on_plugin_exit(qemu_plugin_id_t id, void* udata) {
  (void)id;
  (void)udata;
  if (g_out != NULL) fclose(g_out);
  g_out = NULL;
  for (struct tb_profile* p = g_profile; p != NULL; p = p->next) {
    if (g_profile_out != NULL && p->executed != 0)
      fprintf(g_profile_out, "0x%" PRIx64 " %" PRIu64 "\n", p->vaddr, p->executed);
  }
  if (g_profile_out != NULL) fclose(g_profile_out);
  g_profile_out = NULL;
}

QEMU_PLUGIN_EXPORT int qemu_plugin_install(qemu_plugin_id_t id, const qemu_info_t* info, int argc,
                                           char** argv) {
  (void)info;
  const char* out = NULL;
  for (int k = 0; k < argc; ++k) {
    const char* a = argv[k];
    if (strncmp(a, "begin=", 6) == 0) {
      g_begin_addr = strtoull(a + 6, NULL, 0) & ~1ull; /* Thumb bit */
    } else if (strncmp(a, "end=", 4) == 0) {
      g_end_addr = strtoull(a + 4, NULL, 0) & ~1ull;
    } else if (strncmp(a, "out=", 4) == 0) {
      out = a + 4;
    } else if (strncmp(a, "soft=", 5) == 0 && g_soft_n < MAX_SOFT) {
      char* dash = NULL;
      g_soft_lo[g_soft_n] = strtoull(a + 5, &dash, 0) & ~1ull;
      if (dash == NULL || *dash != '-') {
        fprintf(stderr, "step_count_plugin: soft=%s: expected <lo>-<hi>\n", a + 5);
        return -1;
      }
      g_soft_hi[g_soft_n] = strtoull(dash + 1, NULL, 0);
      ++g_soft_n;
    } else if (strncmp(a, "profile=", 8) == 0) {
      g_profile_out = fopen(a + 8, "w");
      if (g_profile_out == NULL) {
        fprintf(stderr, "step_count_plugin: cannot write %s\n", a + 8);
        return -1;
      }
    } else {
      fprintf(stderr,
              "step_count_plugin: unknown argument '%s' (begin=, end=, out=, soft=, profile=)\n",
              a);
      return -1;
    }
  }
  if (g_begin_addr == 0 || g_end_addr == 0 || out == NULL) {
    fprintf(stderr, "step_count_plugin: begin=, end= and out= are required\n");
    return -1;
  }
  g_out = fopen(out, "w");
  if (g_out == NULL) {
    fprintf(stderr, "step_count_plugin: cannot write %s\n", out);
    return -1;
  }
  fprintf(g_out, "step");
  for (int c = 0; c < C_COUNT; ++c) fprintf(g_out, " %s", kNames[c]);
  fputc('\n', g_out);
  qemu_plugin_register_vcpu_tb_trans_cb(id, on_tb);
  qemu_plugin_register_atexit_cb(id, on_plugin_exit, NULL);
  return 0;
}
