using Microsoft.Extensions.Logging;

namespace ClumsyCore.Tests.Scheduling;

/// <summary>Runs alone: <see cref="DriveTask.LoggerFactory"/> is process-wide, and every task without a logger of its own logs there.</summary>
[CollectionDefinition(Name, DisableParallelization = true)]
public sealed class DriveTaskLoggerFactoryGroup
{
    /// <summary>The collection's name.</summary>
    public const string Name = "DriveTask.LoggerFactory";
}

/// <summary>
/// <see cref="DriveTask.LoggerFactory"/>, where a task logs when its options give no logger (the
/// hosting package sets it to the host's factory): read back as set, a logger of the category
/// <c>ClumsyCore.DriveTask</c>, guarded so that a sink that throws never reaches a task's threads,
/// and null refused.
/// </summary>
[Collection(DriveTaskLoggerFactoryGroup.Name)]
public sealed class DriveTaskLoggerFactoryTests
{
    private static IEnumerable<bool> Ticks(int n)
    {
        for (int i = 0; i < n; i++)
        {
            yield return true;
        }
    }

    [Fact]
    public void ATaskWithoutALoggerOfItsOwn_LogsToTheFactorysDriveTaskLogger_Guarded_AndNullIsRefused()
    {
        ILoggerFactory before = DriveTask.LoggerFactory;
        var factory = new RecordingFactory();
        try
        {
            DriveTask.LoggerFactory = factory;
            Assert.Same(factory, DriveTask.LoggerFactory);
            Assert.Equal(["ClumsyCore.DriveTask"], factory.Categories);

            using var vt = new VirtualTime();
            Assert.Equal(0, DriveTask.WaitDriveTask(Ticks(2), vt.Options(name: "by-factory")));
            Assert.Contains("DriveTask 'by-factory' ended: Completed (stopped_reason 0) after 3 ticks. the movement ended", factory.Logger.Messages);

            factory.Logger.Fails = true; // the sink goes down: the task does not notice
            Assert.Equal(0, DriveTask.WaitDriveTask(Ticks(2), vt.Options(name: "sink-down")));

            Assert.Equal("value", Assert.Throws<ArgumentNullException>(() => DriveTask.LoggerFactory = null!).ParamName);
            Assert.Same(factory, DriveTask.LoggerFactory);
        }
        finally
        {
            DriveTask.LoggerFactory = before;
        }
    }

    /// <summary>A factory handing out one recording logger, remembering the categories asked for.</summary>
    private sealed class RecordingFactory : ILoggerFactory
    {
        private readonly List<string> _categories = [];

        public SinkLogger Logger { get; } = new();

        public string[] Categories
        {
            get
            {
                lock (_categories)
                {
                    return [.. _categories];
                }
            }
        }

        public void AddProvider(ILoggerProvider provider)
        {
        }

        public ILogger CreateLogger(string categoryName)
        {
            lock (_categories)
            {
                _categories.Add(categoryName);
            }

            return Logger;
        }

        public void Dispose()
        {
        }
    }

    /// <summary>Keeps the messages; throws from every call once <see cref="Fails"/> is set.</summary>
    private sealed class SinkLogger : ILogger
    {
        private readonly List<string> _messages = [];
        private volatile bool _fails;

        public bool Fails
        {
            get => _fails;
            set => _fails = value;
        }

        public string[] Messages
        {
            get
            {
                lock (_messages)
                {
                    return [.. _messages];
                }
            }
        }

        public IDisposable? BeginScope<TState>(TState state)
            where TState : notnull => Fails ? throw new InvalidOperationException("the sink is down") : null;

        public bool IsEnabled(LogLevel logLevel) => Fails ? throw new InvalidOperationException("the sink is down") : true;

        public void Log<TState>(LogLevel logLevel, EventId eventId, TState state, Exception? exception, Func<TState, Exception?, string> formatter)
        {
            if (Fails)
            {
                throw new InvalidOperationException("the sink is down");
            }

            lock (_messages)
            {
                _messages.Add(formatter(state, exception));
            }
        }
    }
}
