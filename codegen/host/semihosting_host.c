/* Host stand-in of the target's semihosting calls: stdout and exit(). */
#include <stdio.h>
#include <stdlib.h>

#include "semihosting.h"

void sh_write0(const char* text) { fputs(text, stdout); }

void sh_exit(int status) { exit(status); }
