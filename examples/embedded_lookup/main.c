/* Embedded use of a generated controller.h: no qsc library, no allocation, plain C99.
 * Reads states (QSC_N numbers per line) from stdin and prints the table's input index and value. */
#include <stdio.h>

#include "controller.h"

int main(void) {
  double x[QSC_N];
  for (;;) {
    int i;
    for (i = 0; i < QSC_N; ++i)
      if (scanf("%lf", &x[i]) != 1) return 0;
    {
      const int index = qsc_lookup(x);
      printf("%d", index);
      if (index >= 0) {
        int j;
        for (j = 0; j < QSC_M; ++j) printf(" %.17g", qsc_input(index)[j]);
      }
      printf("\n");
    }
  }
}
