#define _GNU_SOURCE
#include "core/tmpname.h"

#include <limits.h>
#include <sys/stat.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include "core/error.h"

int ef_temp_name(char *out, size_t outsz, const char *path, const char *tag, const char *ext)
{
    static unsigned counter;
    const char *slash = strrchr(path, '/');
    const char *base = slash ? slash + 1 : path;
    const size_t ldir = (size_t)(base - path), lbase0 = strlen(base);
    if (outsz) out[0] = '\0';
    if (!*base) return ef_error_set(EF_ERR_RANGE, "%s: names a folder, not a file", path);
    if (lbase0 > NAME_MAX) return ef_error_set(EF_ERR_RANGE, "%s: file name longer than %d bytes", path, NAME_MAX);
    if (strlen(path) >= PATH_MAX) return ef_error_set(EF_ERR_RANGE, "%s: path longer than %d bytes", path, PATH_MAX - 1);
    char suffix[128];
    const int ls = snprintf(suffix, sizeof suffix, ".%s-%ld-%u%s", tag, (long)getpid(),
                            __atomic_add_fetch(&counter, 1, __ATOMIC_RELAXED), ext ? ext : "");
    if (ls < 0 || (size_t)ls >= sizeof suffix || (size_t)ls + 2 > NAME_MAX)
        return ef_error_set(EF_ERR_RANGE, "%s: temporary suffix too long", path);
    size_t lbase = lbase0;
    if (1 + lbase + (size_t)ls > NAME_MAX) lbase = NAME_MAX - 1 - (size_t)ls;
    const size_t total = ldir + 1 + lbase + (size_t)ls;
    if (total >= PATH_MAX || total >= outsz)
        return ef_error_set(EF_ERR_RANGE, "%s: path too long for a temporary file beside it (limit %d bytes)", path,
                            (int)(outsz < PATH_MAX ? outsz : PATH_MAX) - 1);
    memcpy(out, path, ldir);
    out[ldir] = '.';
    memcpy(out + ldir + 1, base, lbase);
    memcpy(out + ldir + 1 + lbase, suffix, (size_t)ls + 1);
    return 0;
}

int ef_check_writable_file(const char *path)
{
    struct stat st;
    if (lstat(path, &st) != 0) return 0;
    if (S_ISLNK(st.st_mode)) {
        char to[PATH_MAX];
        const ssize_t n = readlink(path, to, sizeof to - 1);
        to[n > 0 ? n : 0] = '\0';
        return ef_error_set(EF_ERR_USAGE, "%s: is a symbolic link (to %s); emofap does not write through links: "
                            "remove the link or write elsewhere", path, n > 0 ? to : "?");
    }
    if (!S_ISREG(st.st_mode))
        return ef_error_set(EF_ERR_USAGE, "%s: exists and is not a regular file (%s); not replacing it", path,
                            S_ISDIR(st.st_mode) ? "a folder" : S_ISFIFO(st.st_mode) ? "a FIFO"
                            : S_ISCHR(st.st_mode) || S_ISBLK(st.st_mode) ? "a device" : "a socket or other");
    return 0;
}
