/* Runs the no_std build of the ris core from C: 7000 draws from the
   weights 1, 2, 0, 4 must never pick index 2 and must pick each other
   index. Exit status 0 when they do. */
#include <stdint.h>
#include <stdio.h>

uint32_t ris_nostd_draw(uint64_t seed);

/* The precompiled `core` names an unwinding personality that a
   panic=abort staticlib never calls. */
void rust_eh_personality(void) {}

int main(void) {
    unsigned counts[4] = {0, 0, 0, 0};
    for (uint64_t seed = 0; seed < 7000; seed++) {
        uint32_t i = ris_nostd_draw(seed);
        if (i > 3) {
            return 2;
        }
        counts[i]++;
    }
    printf("counts %u %u %u %u (expected about 1000 2000 0 4000)\n", counts[0], counts[1],
           counts[2], counts[3]);
    return counts[2] == 0 && counts[0] > 0 && counts[1] > 0 && counts[3] > 0 ? 0 : 1;
}
