#include "common/mv_outfile.h"

#include <errno.h>
#include <signal.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

/* The temporaries open now, for mv_outfile_unlink_open_now: a slot's path is
 * copied before its flag is raised, and the flag lowered before the file is
 * renamed or removed, so a handler sees only whole paths of live files. */
enum { LIVE_SLOTS = 16 };
static char live_path[LIVE_SLOTS][sizeof(((mv_outfile *)0)->tmp)];
static volatile sig_atomic_t live_on[LIVE_SLOTS];
static int live_claimed[LIVE_SLOTS];

static void live_add(const char *tmp)
{
    for (int i = 0; i < LIVE_SLOTS; i++) {
        int free_slot = 0;
        if (__atomic_compare_exchange_n(&live_claimed[i], &free_slot, 1, 0, __ATOMIC_SEQ_CST, __ATOMIC_SEQ_CST)) {
            snprintf(live_path[i], sizeof live_path[i], "%s", tmp);
            __atomic_store_n(&live_on[i], 1, __ATOMIC_SEQ_CST);
            return;
        }
    }
    /* More than LIVE_SLOTS at once: that one is not cleaned up on a second signal. */
}

static void live_remove(const char *tmp)
{
    for (int i = 0; i < LIVE_SLOTS; i++)
        if (__atomic_load_n(&live_claimed[i], __ATOMIC_SEQ_CST) && live_on[i] && !strcmp(live_path[i], tmp)) {
            __atomic_store_n(&live_on[i], 0, __ATOMIC_SEQ_CST);
            __atomic_store_n(&live_claimed[i], 0, __ATOMIC_SEQ_CST);
            return;
        }
}

void mv_outfile_unlink_open_now(void)
{
    for (int i = 0; i < LIVE_SLOTS; i++)
        if (live_on[i])
            unlink(live_path[i]);
}

static void say(char *err, int err_len, const char *path, int e)
{
    if (err && err_len > 0)
        snprintf(err, (size_t)err_len, "%s: cannot write: %s", path, strerror(e));
}

mv_status mv_outfile_open(mv_outfile *o, const char *path, char *err, int err_len)
{
    memset(o, 0, sizeof *o);
    if (!path || !*path || strlen(path) >= sizeof o->path) {
        say(err, err_len, path ? path : "(null)", ENAMETOOLONG);
        return MV_ERR_IO;
    }
    snprintf(o->path, sizeof o->path, "%s", path);
    const char *slash = strrchr(path, '/');
    int dir_len = slash ? (int)(slash - path + 1) : 0;
    snprintf(o->tmp, sizeof o->tmp, "%.*s.%s.tmp-XXXXXX", dir_len, path, slash ? slash + 1 : path);
    int fd = mkstemp(o->tmp);
    if (fd < 0) {
        say(err, err_len, path, errno);
        o->tmp[0] = '\0';
        return MV_ERR_IO;
    }
    /* mkstemp makes it 0600; a result file gets what open(2) would give it. */
    mode_t mask = umask(0);
    umask(mask);
    (void)fchmod(fd, 0666 & ~mask);
    if (!(o->f = fdopen(fd, "w"))) {
        say(err, err_len, path, errno);
        close(fd);
        unlink(o->tmp);
        o->tmp[0] = '\0';
        return MV_ERR_IO;
    }
    live_add(o->tmp);
    return MV_OK;
}

mv_status mv_outfile_commit(mv_outfile *o, char *err, int err_len)
{
    if (!o->f) {
        say(err, err_len, o->path[0] ? o->path : "(output)", EBADF);
        return MV_ERR_IO;
    }
    /* ferror is sticky: one failed fprintf anywhere is seen here. */
    errno = 0;
    int bad = fflush(o->f) != 0 || ferror(o->f);
    int e = errno;
    if (bad && !e) {
        /* The write that failed set errno long ago: one byte more at the end
         * of the doomed file says why again (a full disk, a size limit). */
        int fd = fileno(o->f);
        off_t end = lseek(fd, 0, SEEK_END);
        e = end >= 0 && pwrite(fd, "", 1, end) < 0 ? errno : EIO;
    }
    if (fclose(o->f) != 0 && !bad) {
        bad = 1;
        e = errno;
    }
    o->f = NULL;
    live_remove(o->tmp);
    if (!bad && rename(o->tmp, o->path) != 0) {
        bad = 1;
        e = errno;
    }
    if (bad) {
        unlink(o->tmp);
        say(err, err_len, o->path, e);
        return MV_ERR_IO;
    }
    o->tmp[0] = '\0';
    return MV_OK;
}

void mv_outfile_abort(mv_outfile *o)
{
    if (o->f)
        fclose(o->f);
    o->f = NULL;
    if (o->tmp[0]) {
        live_remove(o->tmp);
        unlink(o->tmp);
    }
    o->tmp[0] = '\0';
}
