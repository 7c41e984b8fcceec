/* Embedded use of a generated controller.h: no qsc library, no allocation, no libm, plain C99.
 * Reads states (QSC_N numbers per line) from stdin and prints the table's input index and value;
 * with --cells, reads cell indices (the quantized symbols a sensor delivers) instead. */
#include <stdio.h>
#include <string.h>

#include "controller.h"

int main(int argc, char** argv) {
  const int cells = argc > 1 && strcmp(argv[1], "--cells") == 0;
  for (;;) {
    int i, index;
    if (cells) {
      long long cell[QSC_N];
      for (i = 0; i < QSC_N; ++i)
        if (scanf("%lld", &cell[i]) != 1) return 0;
      index = qsc_lookup_cell(cell);
    } else {
      double x[QSC_N];
      for (i = 0; i < QSC_N; ++i)
        if (scanf("%lf", &x[i]) != 1) return 0;
      index = qsc_lookup(x);
    }
    printf("%d", index);
    if (index >= 0) {
      int j;
      for (j = 0; j < QSC_M; ++j) printf(" %.17g", qsc_input(index)[j]);
    }
    printf("\n");
  }
}
