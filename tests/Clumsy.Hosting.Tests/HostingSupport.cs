using System.Collections.Concurrent;
using ClumsyCore;
using Microsoft.Extensions.Configuration;
using Microsoft.Extensions.DependencyInjection;
using Microsoft.Extensions.Hosting;
using Microsoft.Extensions.Logging;

// ClumsyCore's Configuration and DriveTask.LoggerFactory are one per process: these tests take turns.
[assembly: CollectionBehavior(DisableTestParallelization = true)]

namespace Clumsy.Hosting.Tests;

/// <summary>What happened, in order, across the drive, the vehicle's service and the other hosted services.</summary>
internal sealed class EventLog
{
    private readonly ConcurrentQueue<string> _events = new();

    public void Add(string e) => _events.Enqueue(e);

    public List<string> All => [.. _events];

    public int IndexOf(string e) => All.IndexOf(e);
}

/// <summary>A drive output that logs every command and zeroing.</summary>
internal sealed class RecordingOutput(EventLog log) : IDriveOutput
{
    public void Command(double speed, double angle) => log.Add(speed == 0 ? "command 0" : "command");

    public void Zero() => log.Add("zero");

    public void KeepAlive()
    {
    }
}

/// <summary>A pilot with one drive whose output records into the log.</summary>
internal sealed class HostPilot : PilotBase
{
    public HostPilot(string name, DriveClock clock, EventLog log, ILogger? logger = null)
        : base(name, clock, logger)
    {
        AddDrive("drive").AttachOutput(new RecordingOutput(log));
    }

    public override Pose ReadPose() => new(0, 0, 0, Clock.Timestamp);

    public override ObstacleReading ReadObstacle() => new(double.PositiveInfinity, Clock.Timestamp, true);
}

/// <summary>A hosted service that drives the vehicle and records when it is told to stop.</summary>
internal sealed class Mover(ClumsyVehicle vehicle, EventLog log) : BackgroundService
{
    private readonly TaskCompletionSource _drove = new(TaskCreationOptions.RunContinuationsAsynchronously);

    /// <summary>Completes once the mover has commanded the drive (ExecuteAsync runs on the thread pool).</summary>
    public Task Drove => _drove.Task;

    protected override async Task ExecuteAsync(CancellationToken stoppingToken)
    {
        vehicle.Pilot.DObject.Set(500, 0);
        log.Add("mover drove");
        _drove.SetResult();
        await Task.Delay(Timeout.Infinite, stoppingToken).ContinueWith(_ => { }, TaskScheduler.Default);
    }

    public override Task StopAsync(CancellationToken cancellationToken)
    {
        log.Add(vehicle.Pilot.DObject.IsZero ? "mover stopping, drive zero" : "mover stopping, drive moving");
        return base.StopAsync(cancellationToken);
    }
}

/// <summary>Captures every log message with its category.</summary>
internal sealed class CapturingLoggerProvider : ILoggerProvider
{
    public ConcurrentQueue<(string Category, LogLevel Level, string Message)> Messages { get; } = new();

    public ILogger CreateLogger(string categoryName) => new Logger(this, categoryName);

    public void Dispose()
    {
    }

    private sealed class Logger(CapturingLoggerProvider owner, string category) : ILogger
    {
        public IDisposable? BeginScope<TState>(TState state)
            where TState : notnull => null;

        public bool IsEnabled(LogLevel logLevel) => true;

        public void Log<TState>(LogLevel logLevel, EventId eventId, TState state, Exception? exception, Func<TState, Exception?, string> formatter) =>
            owner.Messages.Enqueue((category, logLevel, formatter(state, exception)));
    }
}

/// <summary>Builds small hosts; puts the default configuration back in force when disposed.</summary>
internal sealed class HostFixture : IDisposable
{
    private readonly ILoggerFactory _previousLoggerFactory = DriveTask.LoggerFactory;

    /// <summary>A watchdog timeout no loaded machine comes near, so only the shutdown zeroes the drives.</summary>
    public static readonly Dictionary<string, string?> CalmWatchdog = new() { ["Clumsy:DriveTaskTimeout"] = "60000" };

    public EventLog Log { get; } = new();

    public CapturingLoggerProvider Logs { get; } = new();

    public HostApplicationBuilder Builder(IEnumerable<KeyValuePair<string, string?>>? settings = null, string[]? args = null)
    {
        var builder = Host.CreateEmptyApplicationBuilder(new HostApplicationBuilderSettings { Args = args });
        builder.Configuration.AddInMemoryCollection(settings ?? CalmWatchdog);
        if (args is not null)
        {
            builder.Configuration.AddCommandLine(args);
        }

        builder.Logging.AddProvider(Logs);
        builder.Logging.SetMinimumLevel(LogLevel.Debug);
        return builder;
    }

    public Func<IServiceProvider, PilotBase> Pilot(string name) => sp => new HostPilot(name, sp.GetRequiredService<DriveClock>(), Log);

    public void Dispose()
    {
        ClumsyCore.Configuration.Apply(ClumsyCore.Configuration.Default);
        DriveTask.LoggerFactory = _previousLoggerFactory;
        PilotBase.Default = null;
    }
}
