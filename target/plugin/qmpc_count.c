/* qmpc_count: a QEMU TCG plugin counting the guest instructions executed between calls of two
 * marker functions, per interval: in total, by mnemonic and by function.
 *
 *   qemu-system-arm ... -plugin qmpc_qemu_count.so,out=FILE[,begin=SYMBOL][,end=SYMBOL]
 *
 * out (required) is the JSON file written at exit; begin and end name the marker functions
 * (defaults qmpc_marker_begin and qmpc_marker_end, from the qmpc target runtime). An interval
 * starts when the begin marker is entered and ends when the end marker is entered; it holds every
 * instruction executed in between (the code after the begin marker's return, the call of the end
 * marker, the libgcc helpers called on the way), none of the markers' own. Intervals are numbered
 * 0, 1, ... in the order they end. The file, its keys sorted so that equal runs give equal bytes:
 *
 *   {"intervals": [{"functions": {"SYMBOL": n, ...}, "index": 0, "instructions": n,
 *                   "mnemonics": {"ldr": n, ...}}, ...],
 *    "total_instructions": n}
 *
 * A function is the ELF symbol QEMU finds for an instruction's address, as the ELF has it (C++
 * names mangled), or "?" where there is none; a mnemonic is the first word of QEMU's disassembly;
 * total_instructions counts the whole run. A begin marker while an interval is open restarts the
 * interval, an end marker while none is open is ignored, and an interval still open at exit is
 * not written; each of these is reported on standard error.
 *
 * How: when QEMU translates a block of guest code (a TB), the plugin records the mnemonic and
 * function of each instruction as small ids, and whether the block starts at a marker's entry;
 * a callback on every execution of the block adds its record to the open interval. A block can
 * be translated again (after its code is written to, or the translation cache is flushed):
 * records are immutable and shared between equal translations, so that memory grows with the
 * distinct code run, not with translations. QEMU finds symbols in the ELF file it loads
 * (-kernel x.elf), which must not be stripped.
 *
 * Exactness: the execution callback runs as a block starts and counts all of its instructions,
 * which is exact when every block started runs to its end. QEMU takes interrupts only between
 * blocks (and the qmpc runtime enables none); an instruction that raises an exception on purpose
 * (svc, the bkpt of semihosting) ends its block. Only a synchronous fault in the middle of a
 * block (a bus fault, an undefined instruction, an FPU instruction without FPU) stops one early:
 * the count of that block is then too high, but the qmpc runtime's fault handler ends the program
 * there, so no interval closes after it. Instructions skipped by a false IT condition are counted,
 * as the core issues them.
 *
 * Threads: the plugin accepts only a machine with one vCPU (all MPS2 boards), so its callbacks
 * never run at the same time and it takes no lock.
 *
 * Built against QEMU's plugin API version 1 (QEMU 7.2): Debian ships no qemu-plugin.h, so the
 * part used is declared here, after the API's documentation. */
#include <inttypes.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ---- QEMU plugin API, version 1 -------------------------------------------------------------- */

#define QEMU_PLUGIN_EXPORT __attribute__((visibility("default")))

typedef uint64_t qemu_plugin_id_t;

typedef struct qemu_info_t {
  const char* target_name;
  struct {
    int min;
    int cur;
  } version;
  bool system_emulation;
  union {
    struct {
      int smp_vcpus;
      int max_vcpus;
    } system;
  };
} qemu_info_t;

struct qemu_plugin_tb;
struct qemu_plugin_insn;

enum qemu_plugin_cb_flags {
  QEMU_PLUGIN_CB_NO_REGS,
  QEMU_PLUGIN_CB_R_REGS,
  QEMU_PLUGIN_CB_RW_REGS,
};

typedef void (*qemu_plugin_udata_cb_t)(qemu_plugin_id_t id, void* userdata);
typedef void (*qemu_plugin_vcpu_udata_cb_t)(unsigned int vcpu_index, void* userdata);
typedef void (*qemu_plugin_vcpu_tb_trans_cb_t)(qemu_plugin_id_t id, struct qemu_plugin_tb* tb);

void qemu_plugin_register_vcpu_tb_trans_cb(qemu_plugin_id_t id, qemu_plugin_vcpu_tb_trans_cb_t cb);
void qemu_plugin_register_vcpu_tb_exec_cb(struct qemu_plugin_tb* tb, qemu_plugin_vcpu_udata_cb_t cb,
                                          enum qemu_plugin_cb_flags flags, void* userdata);
void qemu_plugin_register_atexit_cb(qemu_plugin_id_t id, qemu_plugin_udata_cb_t cb, void* userdata);
size_t qemu_plugin_tb_n_insns(const struct qemu_plugin_tb* tb);
struct qemu_plugin_insn* qemu_plugin_tb_get_insn(const struct qemu_plugin_tb* tb, size_t idx);
uint64_t qemu_plugin_insn_vaddr(const struct qemu_plugin_insn* insn);
/* An allocated string (GLib's g_strdup, which since GLib 2.46 is malloc: free() releases it). */
char* qemu_plugin_insn_disas(const struct qemu_plugin_insn* insn);
/* A string owned by QEMU, or NULL when no symbol covers the address. */
const char* qemu_plugin_insn_symbol(const struct qemu_plugin_insn* insn);

QEMU_PLUGIN_EXPORT extern int qemu_plugin_version;
QEMU_PLUGIN_EXPORT int qemu_plugin_version = 1;

QEMU_PLUGIN_EXPORT int qemu_plugin_install(qemu_plugin_id_t id, const qemu_info_t* info, int argc,
                                           char** argv);

/* ---- memory ---------------------------------------------------------------------------------- */

static _Noreturn void out_of_memory(void) {
  fputs("qmpc_count: out of memory\n", stderr);
  abort();
}

static void* checked(void* allocation) {
  if (allocation == NULL) out_of_memory();
  return allocation;
}

/* Grows an array of *capacity items of item_size bytes to hold at least needed items. */
static void* reserve(void* items, size_t* capacity, size_t needed, size_t item_size) {
  if (needed <= *capacity) return items;
  size_t grown = *capacity != 0 ? *capacity : 16;
  while (grown < needed) {
    if (grown > SIZE_MAX / 2 / item_size) out_of_memory();
    grown *= 2;
  }
  items = checked(realloc(items, grown * item_size));
  *capacity = grown;
  return items;
}

/* ---- hash index: finds an entry of an array by its contents ---------------------------------- */

/* FNV-1a, 64 bits: start from FNV_OFFSET. */
static uint64_t hash_bytes(uint64_t hash, const void* data, size_t length) {
  const unsigned char* bytes = data;
  for (size_t i = 0; i < length; ++i) hash = (hash ^ bytes[i]) * 0x100000001b3u;
  return hash;
}

static const uint64_t FNV_OFFSET = 0xcbf29ce484222325u;

/* Open addressing with linear probing; a slot holds an entry's number + 1, or 0 when empty.
 * The number of slots is a power of two, at least twice the number of entries. */
struct hash_index {
  uint32_t* slots;
  size_t size;
  size_t used;
};

typedef bool (*entry_matches)(uint32_t entry, const void* key);
typedef uint64_t (*entry_hash)(uint32_t entry);

/* The slot holding the entry that matches key, or the empty slot where it would go. */
static uint32_t* index_probe(const struct hash_index* index, uint64_t hash, entry_matches matches,
                             const void* key) {
  size_t slot = (size_t)hash & (index->size - 1);
  while (index->slots[slot] != 0 && !matches(index->slots[slot] - 1, key)) {
    slot = (slot + 1) & (index->size - 1);
  }
  return &index->slots[slot];
}

static bool never_matches(uint32_t entry, const void* key) {
  (void)entry;
  (void)key;
  return false;
}

/* Makes room for one more entry, rebuilding the index larger when it is half full. */
static void index_make_room(struct hash_index* index, entry_hash hash_of) {
  if (2 * (index->used + 1) <= index->size) return;
  const struct hash_index old = *index;
  index->size = old.size != 0 ? 2 * old.size : 64;
  index->slots = checked(calloc(index->size, sizeof index->slots[0]));
  for (size_t i = 0; i < old.size; ++i) {
    if (old.slots[i] == 0) continue;
    *index_probe(index, hash_of(old.slots[i] - 1), never_matches, NULL) = old.slots[i];
  }
  free(old.slots);
}

static void index_insert(struct hash_index* index, uint32_t* slot, uint32_t entry) {
  *slot = entry + 1;
  ++index->used;
}

/* ---- names: interned strings, each with a small id ------------------------------------------- */

struct name {
  char* text;
  uint64_t hash;
};

struct names {
  struct name* items; /* by id */
  size_t count;
  size_t capacity;
  struct hash_index index;
};

struct name_key {
  const struct names* names;
  const char* text;
  size_t length;
};

/* The callbacks of the hash index and of qsort see one table at a time: this one. */
static const struct names* current_names;

static bool name_matches(uint32_t entry, const void* key) {
  const struct name_key* k = key;
  const char* text = k->names->items[entry].text;
  return strncmp(text, k->text, k->length) == 0 && text[k->length] == '\0';
}

static uint64_t name_hash(uint32_t entry) { return current_names->items[entry].hash; }

/* The id of the first length bytes of text, added to the table if new. */
static uint32_t names_intern(struct names* names, const char* text, size_t length) {
  current_names = names;
  index_make_room(&names->index, name_hash);
  const uint64_t hash = hash_bytes(FNV_OFFSET, text, length);
  const struct name_key key = {names, text, length};
  uint32_t* slot = index_probe(&names->index, hash, name_matches, &key);
  if (*slot != 0) return *slot - 1;
  names->items = reserve(names->items, &names->capacity, names->count + 1, sizeof names->items[0]);
  char* copy = checked(malloc(length + 1));
  memcpy(copy, text, length);
  copy[length] = '\0';
  const uint32_t id = (uint32_t)names->count++;
  names->items[id] = (struct name){copy, hash};
  index_insert(&names->index, slot, id);
  return id;
}

static int compare_text(const void* a, const void* b) {
  const uint32_t x = *(const uint32_t*)a;
  const uint32_t y = *(const uint32_t*)b;
  return strcmp(current_names->items[x].text, current_names->items[y].text);
}

/* The ids of the table in the byte order of their names (the caller frees the array). */
static uint32_t* names_sorted(const struct names* names) {
  uint32_t* ids = checked(malloc((names->count + 1) * sizeof ids[0]));
  for (size_t i = 0; i < names->count; ++i) ids[i] = (uint32_t)i;
  current_names = names;
  qsort(ids, names->count, sizeof ids[0], compare_text);
  return ids;
}

static void names_free(struct names* names) {
  for (size_t i = 0; i < names->count; ++i) free(names->items[i].text);
  free(names->items);
  free(names->index.slots);
}

/* ---- translated blocks ----------------------------------------------------------------------- */

enum tb_role { TB_BODY, TB_BEGIN_MARKER, TB_END_MARKER };

struct insn_ids {
  uint32_t mnemonic;
  uint32_t function;
};

/* What one execution of a block adds: immutable once made, shared by equal translations. */
struct tb_record {
  uint64_t hash;
  uint64_t vaddr;
  enum tb_role role;
  uint32_t total;   /* instructions of the block, the markers' included */
  uint32_t counted; /* those outside the markers, described by ids */
  struct insn_ids ids[];
};

struct records {
  struct tb_record** items;
  size_t count;
  size_t capacity;
  struct hash_index index;
};

/* A marker's entry is the first address QEMU translates in it: a function is entered at its
 * entry, so that is where its first block starts. A later block that starts inside the marker
 * (its code split across a page boundary) does not open or close an interval. */
struct marker {
  const char* name;
  bool seen;
  uint64_t entry;
};

struct interval_counts {
  uint64_t instructions;
  uint64_t* by_mnemonic;
  size_t mnemonic_capacity;
  uint64_t* by_function;
  size_t function_capacity;
};

static struct {
  FILE* out;
  struct marker begin;
  struct marker end;
  struct names mnemonics;
  struct names functions;
  struct records records;
  struct interval_counts* done; /* the closed intervals, in order */
  size_t done_count;
  size_t done_capacity;
  struct interval_counts open;
  bool is_open;
  uint64_t total_instructions;
} state;

static size_t record_size(uint32_t counted) {
  return sizeof(struct tb_record) + counted * sizeof(struct insn_ids);
}

/* Hash of everything after the hash field. */
static uint64_t record_hash(const struct tb_record* r) {
  uint64_t hash = hash_bytes(FNV_OFFSET, &r->vaddr, sizeof r->vaddr);
  hash = hash_bytes(hash, &r->role, sizeof r->role);
  hash = hash_bytes(hash, &r->total, sizeof r->total);
  hash = hash_bytes(hash, &r->counted, sizeof r->counted);
  return hash_bytes(hash, r->ids, r->counted * sizeof r->ids[0]);
}

static bool record_matches(uint32_t entry, const void* key) {
  const struct tb_record* a = state.records.items[entry];
  const struct tb_record* b = key;
  return a->hash == b->hash && a->vaddr == b->vaddr && a->role == b->role && a->total == b->total &&
         a->counted == b->counted && memcmp(a->ids, b->ids, a->counted * sizeof a->ids[0]) == 0;
}

static uint64_t stored_record_hash(uint32_t entry) { return state.records.items[entry]->hash; }

/* The stored record equal to r (then r is freed), or r, now stored. */
static struct tb_record* records_intern(struct tb_record* r) {
  struct records* records = &state.records;
  r->hash = record_hash(r);
  index_make_room(&records->index, stored_record_hash);
  uint32_t* slot = index_probe(&records->index, r->hash, record_matches, r);
  if (*slot != 0) {
    free(r);
    return records->items[*slot - 1];
  }
  records->items =
      reserve(records->items, &records->capacity, records->count + 1, sizeof records->items[0]);
  records->items[records->count] = r;
  index_insert(&records->index, slot, (uint32_t)records->count++);
  return r;
}

static bool is_marker(const char* symbol) {
  return symbol != NULL &&
         (strcmp(symbol, state.begin.name) == 0 || strcmp(symbol, state.end.name) == 0);
}

/* Whether a block starting at vaddr, in the function symbol, is the entry of marker m. */
static bool enters(struct marker* m, const char* symbol, uint64_t vaddr) {
  if (symbol == NULL || strcmp(symbol, m->name) != 0) return false;
  if (!m->seen) {
    m->seen = true;
    m->entry = vaddr;
  }
  return vaddr == m->entry;
}

static enum tb_role role_of(const char* symbol, uint64_t vaddr) {
  if (enters(&state.begin, symbol, vaddr)) return TB_BEGIN_MARKER;
  if (enters(&state.end, symbol, vaddr)) return TB_END_MARKER;
  return TB_BODY;
}

static uint32_t mnemonic_id(const struct qemu_plugin_insn* insn) {
  char* text = qemu_plugin_insn_disas(insn);
  const char* word = text != NULL && text[0] != '\0' ? text : "?";
  const uint32_t id = names_intern(&state.mnemonics, word, strcspn(word, " \t"));
  free(text);
  return id;
}

static void on_tb_exec(unsigned int vcpu_index, void* userdata);

static void on_tb_translate(qemu_plugin_id_t id, struct qemu_plugin_tb* tb) {
  (void)id;
  const size_t n = qemu_plugin_tb_n_insns(tb);
  struct tb_record* r = checked(malloc(record_size((uint32_t)n)));
  *r = (struct tb_record){.total = (uint32_t)n};
  for (size_t i = 0; i < n; ++i) {
    const struct qemu_plugin_insn* insn = qemu_plugin_tb_get_insn(tb, i);
    const char* symbol = qemu_plugin_insn_symbol(insn);
    if (i == 0) {
      r->vaddr = qemu_plugin_insn_vaddr(insn);
      r->role = role_of(symbol, r->vaddr);
    }
    if (is_marker(symbol)) continue;
    const char* function = symbol != NULL ? symbol : "?";
    r->ids[r->counted].mnemonic = mnemonic_id(insn);
    r->ids[r->counted].function = names_intern(&state.functions, function, strlen(function));
    ++r->counted;
  }
  qemu_plugin_register_vcpu_tb_exec_cb(tb, on_tb_exec, QEMU_PLUGIN_CB_NO_REGS, records_intern(r));
}

/* ---- intervals ------------------------------------------------------------------------------- */

static void open_interval(void) {
  if (state.is_open) {
    fprintf(stderr, "qmpc_count: %s entered again before %s: the interval restarts\n",
            state.begin.name, state.end.name);
    free(state.open.by_mnemonic);
    free(state.open.by_function);
  }
  state.open = (struct interval_counts){0};
  state.is_open = true;
}

static void close_interval(void) {
  if (!state.is_open) {
    fprintf(stderr, "qmpc_count: %s entered with no interval open: ignored\n", state.end.name);
    return;
  }
  state.done =
      reserve(state.done, &state.done_capacity, state.done_count + 1, sizeof state.done[0]);
  state.done[state.done_count++] = state.open; /* the counters move to the closed interval */
  state.open = (struct interval_counts){0};
  state.is_open = false;
}

/* Sizes an interval's counters to ids that exist now, the new ones zero. */
static uint64_t* counters_for(uint64_t* counters, size_t* capacity, size_t ids) {
  const size_t old = *capacity;
  counters = reserve(counters, capacity, ids, sizeof counters[0]);
  memset(counters + old, 0, (*capacity - old) * sizeof counters[0]);
  return counters;
}

static void add_block(struct interval_counts* c, const struct tb_record* r) {
  c->by_mnemonic = counters_for(c->by_mnemonic, &c->mnemonic_capacity, state.mnemonics.count);
  c->by_function = counters_for(c->by_function, &c->function_capacity, state.functions.count);
  c->instructions += r->counted;
  for (uint32_t i = 0; i < r->counted; ++i) {
    ++c->by_mnemonic[r->ids[i].mnemonic];
    ++c->by_function[r->ids[i].function];
  }
}

static void on_tb_exec(unsigned int vcpu_index, void* userdata) {
  (void)vcpu_index;
  const struct tb_record* r = userdata;
  state.total_instructions += r->total;
  if (r->role == TB_BEGIN_MARKER) open_interval();
  if (r->role == TB_END_MARKER) close_interval();
  if (state.is_open) add_block(&state.open, r);
}

/* ---- output ---------------------------------------------------------------------------------- */

static void write_json_string(FILE* out, const char* text) {
  fputc('"', out);
  for (const unsigned char* c = (const unsigned char*)text; *c != '\0'; ++c) {
    if (*c == '"' || *c == '\\') {
      fprintf(out, "\\%c", *c);
    } else if (*c < 0x20) {
      fprintf(out, "\\u%04x", *c);
    } else {
      fputc(*c, out);
    }
  }
  fputc('"', out);
}

/* One "key": {name: count, ...} member, the names in byte order, zero counts left out. */
static void write_counts(FILE* out, const char* key, const struct names* names,
                         const uint32_t* sorted, const uint64_t* counts, size_t known) {
  fprintf(out, "      \"%s\": {", key);
  const char* separator = "\n";
  for (size_t i = 0; i < names->count; ++i) {
    const uint32_t id = sorted[i];
    if (id >= known || counts[id] == 0) continue;
    fprintf(out, "%s        ", separator);
    write_json_string(out, names->items[id].text);
    fprintf(out, ": %" PRIu64, counts[id]);
    separator = ",\n";
  }
  fputs(separator[0] == ',' ? "\n      }" : "}", out);
}

static void write_interval(FILE* out, size_t index, const uint32_t* mnemonics,
                           const uint32_t* functions) {
  const struct interval_counts* c = &state.done[index];
  fputs("    {\n", out);
  write_counts(out, "functions", &state.functions, functions, c->by_function, c->function_capacity);
  fprintf(out, ",\n      \"index\": %zu,\n      \"instructions\": %" PRIu64 ",\n", index,
          c->instructions);
  write_counts(out, "mnemonics", &state.mnemonics, mnemonics, c->by_mnemonic, c->mnemonic_capacity);
  fputs("\n    }", out);
}

static void write_json(FILE* out) {
  uint32_t* mnemonics = names_sorted(&state.mnemonics);
  uint32_t* functions = names_sorted(&state.functions);
  fputs("{\n  \"intervals\": [", out);
  for (size_t i = 0; i < state.done_count; ++i) {
    fputs(i == 0 ? "\n" : ",\n", out);
    write_interval(out, i, mnemonics, functions);
  }
  fprintf(out, "%s],\n  \"total_instructions\": %" PRIu64 "\n}\n",
          state.done_count != 0 ? "\n  " : "", state.total_instructions);
  free(mnemonics);
  free(functions);
}

static void free_state(void) {
  for (size_t i = 0; i < state.done_count; ++i) {
    free(state.done[i].by_mnemonic);
    free(state.done[i].by_function);
  }
  free(state.done);
  free(state.open.by_mnemonic);
  free(state.open.by_function);
  for (size_t i = 0; i < state.records.count; ++i) free(state.records.items[i]);
  free(state.records.items);
  free(state.records.index.slots);
  names_free(&state.mnemonics);
  names_free(&state.functions);
}

static void on_qemu_exit(qemu_plugin_id_t id, void* userdata) {
  (void)id;
  (void)userdata;
  if (state.is_open) {
    fprintf(stderr, "qmpc_count: an interval was still open at exit: not written\n");
  }
  write_json(state.out);
  if (fclose(state.out) != 0) perror("qmpc_count: writing the output file");
  free_state();
}

/* ---- installation ---------------------------------------------------------------------------- */

/* Takes one "key=value" argument; false if it is not one of out, begin and end. */
static bool parse_argument(const char* argument, const char** out_path) {
  const char* value = strchr(argument, '=');
  if (value == NULL) return false;
  const size_t key_length = (size_t)(value - argument);
  ++value;
  if (key_length == 3 && strncmp(argument, "out", 3) == 0) {
    *out_path = value;
  } else if (key_length == 5 && strncmp(argument, "begin", 5) == 0) {
    state.begin.name = value;
  } else if (key_length == 3 && strncmp(argument, "end", 3) == 0) {
    state.end.name = value;
  } else {
    return false;
  }
  return true;
}

QEMU_PLUGIN_EXPORT int qemu_plugin_install(qemu_plugin_id_t id, const qemu_info_t* info, int argc,
                                           char** argv) {
  if (info->system_emulation && info->system.max_vcpus > 1) {
    fputs("qmpc_count: needs a machine with a single vCPU (it takes no locks)\n", stderr);
    return 1;
  }
  state.begin.name = "qmpc_marker_begin";
  state.end.name = "qmpc_marker_end";
  const char* out_path = NULL;
  for (int i = 0; i < argc; ++i) {
    if (!parse_argument(argv[i], &out_path)) {
      fprintf(stderr, "qmpc_count: unknown argument '%s' (out=, begin=, end=)\n", argv[i]);
      return 1;
    }
  }
  if (out_path == NULL) {
    fputs("qmpc_count: needs out=FILE, the JSON file to write\n", stderr);
    return 1;
  }
  /* Opened now, so that a path that cannot be written fails before the run, not after it. */
  state.out = fopen(out_path, "w");
  if (state.out == NULL) {
    perror(out_path);
    return 1;
  }
  qemu_plugin_register_vcpu_tb_trans_cb(id, on_tb_translate);
  qemu_plugin_register_atexit_cb(id, on_qemu_exit, NULL);
  return 0;
}
