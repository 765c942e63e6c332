#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "instance.h"

static const struct { const char *name; LogCategory bit; } CATEGORIES[] = {
    {"logStatusError", LOG_ERROR},
    {"logStatusWarning", LOG_WARNING},
    {"logEvents", LOG_EVENTS},
    {"logAll", LOG_ALL},
    {"logStatusDiscard", LOG_DISCARD},
};

unsigned log_category_from_name(const char *name)
{
    if (!name)
        return 0;
    for (size_t i = 0; i < sizeof CATEGORIES / sizeof CATEGORIES[0]; i++)
        if (strcmp(name, CATEGORIES[i].name) == 0)
            return CATEGORIES[i].bit;
    return 0;
}

static const char *category_name(LogCategory bit)
{
    for (size_t i = 0; i < sizeof CATEGORIES / sizeof CATEGORIES[0]; i++)
        if (CATEGORIES[i].bit == bit)
            return CATEGORIES[i].name;
    return "logAll";
}

/* Messages reach the logger pre-formatted; the logger treats its message argument as a
 * printf format, so every '%' in the text is doubled. */
void log_message(Instance *inst, fmi2Status status, LogCategory category, const char *fmt, ...)
{
    if (!inst || !inst->cb.logger || !(inst->log_enabled & category))
        return;
    char text[1024], escaped[2 * sizeof text];
    va_list args;
    va_start(args, fmt);
    vsnprintf(text, sizeof text, fmt, args);
    va_end(args);
    size_t j = 0;
    for (size_t i = 0; text[i] && j + 2 < sizeof escaped; i++) {
        if (text[i] == '%')
            escaped[j++] = '%';
        escaped[j++] = text[i];
    }
    escaped[j] = '\0';
    inst->cb.logger(inst->cb.componentEnvironment, inst->name ? inst->name : "PIGA", status,
                    category_name(category), escaped);
}
