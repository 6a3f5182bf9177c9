/* status.c -- constant messages for rths_status (see rths/status.h). */
#include "rths/status.h"

const char *rths_status_str(rths_status s) {
  switch (s) {
#define RTHS_X_CASE(name, code, msg) case name: return msg;
    RTHS_STATUS_LIST(RTHS_X_CASE)
#undef RTHS_X_CASE
  }
  return "unknown status";
}
