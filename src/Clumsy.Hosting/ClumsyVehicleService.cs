using ClumsyCore;
using Microsoft.Extensions.DependencyInjection;
using Microsoft.Extensions.Hosting;
using Microsoft.Extensions.Logging;
using Microsoft.Extensions.Options;

namespace Clumsy.Hosting;

/// <summary>
/// Runs one vehicle in the host: puts the bound configuration in force and routes DriveTask logging to
/// the host's <see cref="ILoggerFactory"/>, starts the pilot (its watchdog) and the queue before any
/// hosted service starts, and zeroes every drive the moment the host begins to stop — on
/// <see cref="IHostApplicationLifetime.ApplicationStopping"/> and again in <see cref="StoppingAsync"/>,
/// both before any hosted service's <c>StopAsync</c> — then stops the queue, waits for it, and zeroes
/// once more when every hosted service has stopped.
/// </summary>
internal sealed class ClumsyVehicleService : IHostedLifecycleService
{
    private readonly string _name;
    private readonly IServiceProvider _services;
    private readonly IOptions<Configuration> _configuration;
    private readonly IOptionsMonitor<ClumsyVehicleOptions> _options;
    private readonly ILoggerFactory _loggerFactory;
    private readonly IHostApplicationLifetime? _lifetime;
    private readonly ILogger _logger;

    /// <summary>The vehicle, once started.</summary>
    private ClumsyVehicle? _vehicle;

    /// <summary>The ApplicationStopping registration.</summary>
    private CancellationTokenRegistration _onStopping;

    /// <summary>DriveTask's logger factory before this host set its own.</summary>
    private ILoggerFactory? _previousLoggerFactory;

    /// <summary>Whether the queue was stopped for the shutdown (0 or 1).</summary>
    private int _queueStopped;

    public ClumsyVehicleService(string name, IServiceProvider services)
    {
        _name = name;
        _services = services;
        _configuration = services.GetRequiredService<IOptions<Configuration>>();
        _options = services.GetRequiredService<IOptionsMonitor<ClumsyVehicleOptions>>();
        _loggerFactory = services.GetRequiredService<ILoggerFactory>();
        _lifetime = services.GetService<IHostApplicationLifetime>();
        _logger = _loggerFactory.CreateLogger("Clumsy.Hosting.ClumsyVehicle");
    }

    public Task StartingAsync(CancellationToken cancellationToken)
    {
        Configuration configuration = _configuration.Value; // validated at start (ValidateOnStart) before this runs
        Configuration.Apply(configuration);
        _previousLoggerFactory = DriveTask.LoggerFactory;
        DriveTask.LoggerFactory = _loggerFactory;
        ClumsyVehicleOptions options = _options.Get(_name);
        _vehicle = _services.GetRequiredKeyedService<ClumsyVehicle>(_name); // the pilot's watchdog and the queue's thread start here
        if (options.IsDefaultPilot)
        {
            PilotBase.Default = _vehicle.Pilot;
        }

        if (_lifetime is not null)
        {
            _onStopping = _lifetime.ApplicationStopping.Register(static s => ((ClumsyVehicleService)s!).ZeroForShutdown("the host began to stop"), this);
        }

        HostingLog.Started(_logger, _name, _vehicle.Clock.IsVirtual ? "virtual" : "real-time", _vehicle.Pilot.Timeout.TotalMilliseconds, Configuration.conf);
        return Task.CompletedTask;
    }

    public Task StartAsync(CancellationToken cancellationToken) => Task.CompletedTask;

    public Task StartedAsync(CancellationToken cancellationToken) => Task.CompletedTask;

    public Task StoppingAsync(CancellationToken cancellationToken)
    {
        ZeroForShutdown("the host is stopping");
        return Task.CompletedTask;
    }

    public async Task StopAsync(CancellationToken cancellationToken)
    {
        if (_vehicle is not { } vehicle)
        {
            return;
        }

        ZeroForShutdown("the host is stopping"); // does nothing more if StoppingAsync did it (a host without lifecycle phases calls only this)
        TimeSpan limit = _options.Get(_name).QueueStopTimeout;
        using var timeout = CancellationTokenSource.CreateLinkedTokenSource(cancellationToken);
        timeout.CancelAfter(limit);
        try
        {
            await vehicle.Queue.WaitIdleAsync(timeout.Token).ConfigureAwait(false);
        }
        catch (OperationCanceledException)
        {
            HostingLog.QueueDidNotStop(_logger, _name, limit.TotalMilliseconds);
        }
        catch (InvalidOperationException)
        {
            // The host is being stopped from the queue's own work, which cannot be waited for.
        }
    }

    public Task StoppedAsync(CancellationToken cancellationToken)
    {
        if (_vehicle is not { } vehicle)
        {
            return Task.CompletedTask;
        }

        _onStopping.Dispose();
        ZeroDrives(); // once more: whatever another service wrote while it was stopping
        if (ReferenceEquals(PilotBase.Default, vehicle.Pilot))
        {
            PilotBase.Default = null;
        }

        if (ReferenceEquals(DriveTask.LoggerFactory, _loggerFactory) && _previousLoggerFactory is not null)
        {
            DriveTask.LoggerFactory = _previousLoggerFactory; // the host's factory is disposed with it
        }

        HostingLog.Stopped(_logger, _name, vehicle.Pilot.Zeroings, vehicle.Pilot.WatchdogStops, vehicle.Pilot.RefusedWrites);
        return Task.CompletedTask;
    }

    /// <summary>Zeroes every drive (first, every time), then stops the queue (once).</summary>
    private void ZeroForShutdown(string why)
    {
        if (_vehicle is not { } vehicle)
        {
            return;
        }

        ZeroDrives();
        if (Interlocked.Exchange(ref _queueStopped, 1) == 0)
        {
            int skipped = vehicle.Queue.Stop(why);
            HostingLog.ZeroedForShutdown(_logger, _name, why, skipped);
        }
    }

    /// <summary>Zeroes every drive of the pilot and stops its running DriveTask; a drive that fails to zero is logged.</summary>
    private void ZeroDrives()
    {
        try
        {
            _vehicle?.Pilot.DriveStop();
        }
        catch (AggregateException ex)
        {
            HostingLog.ZeroFailed(_logger, _name, ex);
        }
        catch (ObjectDisposedException)
        {
            // Disposed already: disposing zeroed it.
        }
    }
}
