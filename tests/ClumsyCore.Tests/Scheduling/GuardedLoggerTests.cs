using Microsoft.Extensions.Logging;
using Microsoft.Extensions.Logging.Abstractions;

namespace ClumsyCore.Tests.Scheduling;

/// <summary>Runs alone: <see cref="GuardedLogger.Failures"/> is process-wide, and other tests log to sinks that throw.</summary>
[CollectionDefinition(Name, DisableParallelization = true)]
public sealed class GuardedLoggerGroup
{
    /// <summary>The collection's name.</summary>
    public const string Name = "GuardedLogger";
}

/// <summary>
/// A log sink that throws never escapes <see cref="GuardedLogger"/>, whichever call throws: the
/// engine's generated log calls ask <c>IsEnabled</c> first, on the loop and watchdog threads.
/// </summary>
[Collection(GuardedLoggerGroup.Name)]
public sealed class GuardedLoggerTests
{
    [Fact]
    public void ASinkThatThrowsEverywhere_IsDisabled_HasNoScope_AndEachFailureIsCounted()
    {
        ILogger guarded = GuardedLogger.Guard(new ThrowingEverywhere());

        long before = GuardedLogger.Failures;
        Assert.False(guarded.IsEnabled(LogLevel.Error));
        Assert.Equal(before + 1, GuardedLogger.Failures);
        Assert.Null(guarded.BeginScope("scope"));
        Assert.Equal(before + 2, GuardedLogger.Failures);
        guarded.Log(LogLevel.Error, new EventId(1), "state", null, (s, _) => s);
        Assert.Equal(before + 3, GuardedLogger.Failures);
    }

    [Fact]
    public void AWorkingSink_IsAskedAndTold_ThroughTheGuard()
    {
        var sink = new ListLogger();
        ILogger guarded = GuardedLogger.Guard(sink);

        Assert.True(guarded.IsEnabled(LogLevel.Debug));
        guarded.Log(LogLevel.Warning, new EventId(7), "hello", null, (s, _) => s);

        Assert.Equal((LogLevel.Warning, "hello"), Assert.Single(sink.Entries));
        Assert.Same(guarded, GuardedLogger.Guard(guarded)); // guarded once
        Assert.Same(NullLogger.Instance, GuardedLogger.Guard(null));
        Assert.Same(NullLogger.Instance, GuardedLogger.Guard(NullLogger.Instance)); // nothing to guard
    }

    private sealed class ThrowingEverywhere : ILogger
    {
        public IDisposable? BeginScope<TState>(TState state)
            where TState : notnull => throw new InvalidOperationException("no scopes today");

        public bool IsEnabled(LogLevel logLevel) => throw new InvalidOperationException("the sink is down");

        public void Log<TState>(LogLevel logLevel, EventId eventId, TState state, Exception? exception, Func<TState, Exception?, string> formatter) =>
            throw new InvalidOperationException("the sink is down");
    }
}
