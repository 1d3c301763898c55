using System.Diagnostics;
using System.Runtime.ExceptionServices;
using Microsoft.Extensions.Logging;

namespace ClumsyCore.Tests.Reliability;

/// <summary>How many random cases the property tests run, and with which seed.</summary>
/// <remarks>
/// <para><c>CLUMSY_PROPERTY_ITERATIONS=200000</c> runs the long version of every property test
/// (the default is each test's own count, at least 10,000 scenarios for the DriveTask property).</para>
/// <para>A failing case prints CsCheck's seed; replay it with <c>CsCheck_Seed=&lt;seed&gt;</c> (read by
/// CsCheck itself) or <c>CLUMSY_PROPERTY_SEED=&lt;seed&gt;</c>.</para>
/// </remarks>
internal static class PropertyRun
{
    /// <summary>The iteration count: the environment's, else <paramref name="normal"/>.</summary>
    public static long Iterations(long normal)
    {
        string? s = Environment.GetEnvironmentVariable("CLUMSY_PROPERTY_ITERATIONS");
        return long.TryParse(s, out long n) && n > 0 ? n : normal;
    }

    /// <summary>The seed to replay, or null for a random one (CsCheck also reads <c>CsCheck_Seed</c>).</summary>
    public static string? Seed => Environment.GetEnvironmentVariable("CLUMSY_PROPERTY_SEED") is { Length: > 0 } s ? s : null;
}

/// <summary>Runs a scenario on its own thread so a deadlock fails the case instead of hanging the run.</summary>
internal static class HangGuard
{
    /// <summary>
    /// For property tests: runs <paramref name="body"/> under the guard unless an earlier case of the
    /// same test hung. After a hang the remaining cases are skipped (their threads would pile up
    /// behind the stuck one), so CsCheck reports the hung case and its seed instead of the run
    /// being killed by the hang timeout.
    /// </summary>
    public static string RunCase(ref int hung, Func<string> body, TimeSpan limit, Func<string> what)
    {
        if (Volatile.Read(ref hung) != 0)
        {
            return "skipped after a hang";
        }

        string result = string.Empty;
        try
        {
            Run(() => result = body(), limit, what);
        }
        catch (TimeoutException)
        {
            Interlocked.Exchange(ref hung, 1);
            throw;
        }

        return result;
    }

    /// <summary>Runs <paramref name="body"/>; throws <see cref="TimeoutException"/> if it does not return in <paramref name="limit"/> (real time).</summary>
    public static void Run(Action body, TimeSpan limit, Func<string> what)
    {
        ExceptionDispatchInfo? error = null;
        var thread = new Thread(() =>
        {
            try
            {
                body();
            }
            catch (Exception ex)
            {
                error = ExceptionDispatchInfo.Capture(ex);
            }
        })
        {
            IsBackground = true,
            Name = "reliability-scenario",
        };
        thread.Start();
        if (!thread.Join(limit))
        {
            throw new TimeoutException($"The scenario did not finish within {limit.TotalSeconds:0} s of real time (a hang): {what()}");
        }

        error?.Throw();
    }
}

/// <summary>A logger that keeps every entry with its exception, thread-safe.</summary>
internal sealed class RecordingLogger : ILogger
{
    private readonly List<(LogLevel Level, string Message, Exception? Exception)> _entries = [];

    public IReadOnlyList<(LogLevel Level, string Message, Exception? Exception)> Entries
    {
        get
        {
            lock (_entries)
            {
                return _entries.ToArray();
            }
        }
    }

    public IDisposable? BeginScope<TState>(TState state)
        where TState : notnull => null;

    public bool IsEnabled(LogLevel logLevel) => true;

    public void Log<TState>(LogLevel logLevel, EventId eventId, TState state, Exception? exception, Func<TState, Exception?, string> formatter)
    {
        lock (_entries)
        {
            _entries.Add((logLevel, formatter(state, exception), exception));
        }
    }

    /// <summary>Whether <paramref name="ex"/> (or an exception wrapping it) was logged at Error or above.</summary>
    public bool LoggedError(Exception ex) => Entries.Any(e => e.Level >= LogLevel.Error && e.Exception is { } logged && Faults.Carries(logged, ex));
}

/// <summary>Helpers to find an injected exception in what the engine reports.</summary>
internal static class Faults
{
    /// <summary>Whether <paramref name="reported"/> is <paramref name="injected"/> or carries it (inner exceptions, aggregates).</summary>
    public static bool Carries(Exception? reported, Exception injected)
    {
        if (reported is null)
        {
            return false;
        }

        if (ReferenceEquals(reported, injected))
        {
            return true;
        }

        if (reported is AggregateException agg && agg.InnerExceptions.Any(e => Carries(e, injected)))
        {
            return true;
        }

        return Carries(reported.InnerException, injected);
    }
}

/// <summary>Measures the process's threads and managed memory, letting finished threads die first.</summary>
internal static class ProcessProbe
{
    public static int ThreadCount()
    {
        using var p = Process.GetCurrentProcess();
        p.Refresh();
        return p.Threads.Count;
    }

    /// <summary>Collects garbage and waits (real time, up to <paramref name="limit"/>) until the thread count is at most <paramref name="target"/>; returns the last count.</summary>
    public static int SettleThreads(int target, TimeSpan limit)
    {
        var sw = Stopwatch.StartNew();
        int count;
        while (true)
        {
            GC.Collect();
            GC.WaitForPendingFinalizers();
            count = ThreadCount();
            if (count <= target || sw.Elapsed > limit)
            {
                return count;
            }

            Thread.Sleep(50);
        }
    }

    public static long Memory()
    {
        GC.Collect();
        GC.WaitForPendingFinalizers();
        GC.Collect();
        return GC.GetTotalMemory(true);
    }
}
