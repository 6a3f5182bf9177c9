/* shm_map.c -- map the shared-memory I/O region (configuration time; see rths/hal_shm.h). */
#include <fcntl.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include "rths/hal_shm.h"

rths_status rths_shm_map(const char *name, rths_shm_region **out) {
  if (!name || !out) return RTHS_E_NULL;
  *out = NULL;
  if (name[0] != '/' || strlen(name) < 2 || strlen(name) > 250 || strchr(name + 1, '/'))
    return RTHS_E_RANGE;
  const int fd = shm_open(name, O_RDWR | O_CREAT, 0600);
  if (fd < 0) return RTHS_E_HAL;
  struct stat sb;
  rths_status s = RTHS_OK;
  if (fstat(fd, &sb) != 0) s = RTHS_E_HAL;
  else if (sb.st_size == 0 && ftruncate(fd, (off_t)sizeof(rths_shm_region)) != 0) s = RTHS_E_HAL;
  else if (sb.st_size != 0 && (size_t)sb.st_size != sizeof(rths_shm_region)) s = RTHS_E_SIZE;
  void *p = MAP_FAILED;
  if (s == RTHS_OK) {
    p = mmap(NULL, sizeof(rths_shm_region), PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0);
    if (p == MAP_FAILED) s = RTHS_E_HAL;
  }
  close(fd); /* the mapping keeps the object alive */
  if (s != RTHS_OK) return s;
  s = rths_shm_region_check((rths_shm_region *)p);
  if (s != RTHS_OK) {
    munmap(p, sizeof(rths_shm_region));
    return s;
  }
  *out = (rths_shm_region *)p;
  return RTHS_OK;
}

void rths_shm_unmap(rths_shm_region *r) {
  if (r) munmap(r, sizeof *r);
}

void rths_shm_unlink(const char *name) {
  if (name) (void)shm_unlink(name);
}
