using Microsoft.Extensions.Logging;
using Microsoft.Extensions.Logging.Abstractions;

namespace ClumsyCore;

/// <summary>
/// Wraps the logger a program hands to Clumsy so that a failing log sink never escapes a Clumsy
/// thread: Microsoft.Extensions.Logging rethrows a provider's exception, which on a loop, watchdog or
/// queue thread would end the process. A failure is counted (<see cref="Failures"/>) and dropped.
/// </summary>
/// <remarks>
/// It cannot make a hanging sink return; that is why every stop zeroes the drives before it logs.
/// Thread-safe: it only forwards.
/// </remarks>
internal sealed class GuardedLogger : ILogger
{
    /// <summary>Log calls that threw, in this process.</summary>
    private static long s_failures;

    private readonly ILogger _inner;

    private GuardedLogger(ILogger inner) => _inner = inner;

    /// <summary>Log calls that threw and were dropped, in this process.</summary>
    public static long Failures => Interlocked.Read(ref s_failures);

    /// <summary>The guarded form of <paramref name="logger"/> (null: nowhere; already guarded: itself).</summary>
    /// <param name="logger">The program's logger.</param>
    /// <returns>A logger whose calls never throw.</returns>
    public static ILogger Guard(ILogger? logger) => logger switch
    {
        null => NullLogger.Instance,
        NullLogger or GuardedLogger => logger,
        _ => new GuardedLogger(logger),
    };

    /// <inheritdoc/>
    public IDisposable? BeginScope<TState>(TState state)
        where TState : notnull
    {
        try
        {
            return _inner.BeginScope(state);
        }
        catch (Exception)
        {
            Interlocked.Increment(ref s_failures);
            return null;
        }
    }

    /// <inheritdoc/>
    public bool IsEnabled(LogLevel logLevel)
    {
        try
        {
            return _inner.IsEnabled(logLevel);
        }
        catch (Exception)
        {
            Interlocked.Increment(ref s_failures);
            return false;
        }
    }

    /// <inheritdoc/>
    public void Log<TState>(LogLevel logLevel, EventId eventId, TState state, Exception? exception, Func<TState, Exception?, string> formatter)
    {
        try
        {
            _inner.Log(logLevel, eventId, state, exception, formatter);
        }
        catch (Exception)
        {
            Interlocked.Increment(ref s_failures);
        }
    }
}
